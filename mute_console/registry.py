"""Named factories: how propagation models, source-level models and TL fields are chosen by name.

:class:`Registry` maps a name (and any aliases) to a factory. :meth:`Registry.get`
calls the factory with the caller's options every time and returns what it
returns; the registry itself caches nothing. A class registered as its own
factory therefore gives a new instance per call; a factory that builds
something expensive and read-only may hand back one shared object (the TL
table surrogate is decoded once per process).

An unknown name raises :class:`UnknownNameError`, a one-line
:class:`~mute_console.errors.MuteError` (the CLI prints it and exits with code 2)
that is also a :class:`KeyError`, naming the known names.

>>> shapes = Registry[str]("shape")
>>> shapes.register("square", lambda side=1.0: f"square {side:g} m", aliases=("box",))
>>> shapes.get("box", side=2.0)
'square 2 m'
>>> shapes.names()
('square',)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any

from mute_console.errors import MuteError


class UnknownNameError(MuteError, KeyError):
    """A name no registry entry answers to; the message lists the known names."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def _same(name: str) -> str:
    return name


class Registry[T]:
    """Named factories of ``T``, looked up by name or alias.

    ``kind`` names the things in error messages (``"propagation model"``).
    ``normalise`` maps every name, registered or asked for, to its lookup key
    (e.g. case-folding); by default names match exactly.
    """

    def __init__(self, kind: str, *, normalise: Callable[[str], str] = _same) -> None:
        self.kind = kind
        self._normalise = normalise
        self._factories: dict[str, Callable[..., T]] = {}
        self._keys: dict[str, str] = {}  # normalised name or alias -> registered name

    def register(self, name: str, factory: Callable[..., T], *, aliases: Iterable[str] = ()) -> None:
        """Make ``factory`` available as ``get(name, **options)``, and under each of ``aliases``.

        Registering the same factory again under the same name is a no-op; a
        name or alias already taken by another entry is a :class:`ValueError`.
        """
        if not isinstance(name, str) or not name:
            raise TypeError(f"a {self.kind} needs a non-empty string name")
        known = self._factories.get(name)
        if known is not None and known is not factory:
            raise ValueError(f"a {self.kind} named {name!r} is already registered")
        for key in (self._normalise(name), *(self._normalise(a) for a in aliases)):
            if self._keys.get(key, name) != name:
                raise ValueError(f"{key!r} already names the {self.kind} {self._keys[key]!r}")
        self._factories[name] = factory
        self._keys[self._normalise(name)] = name
        for alias in aliases:
            self._keys[self._normalise(alias)] = name

    def canonical(self, name: str) -> str:
        """The registered name ``name`` (a name or an alias) stands for; :class:`UnknownNameError` if none."""
        try:
            return self._keys[self._normalise(str(name))]
        except KeyError:
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}; choose one of {', '.join(self.names())}"
            ) from None

    def factory(self, name: str) -> Callable[..., T]:
        """The factory registered as ``name`` (or an alias of it)."""
        return self._factories[self.canonical(name)]

    def get(self, name: str, **options: Any) -> T:
        """``factory(**options)`` of the entry ``name`` (or an alias of it), called afresh each time."""
        return self.factory(name)(**options)

    def names(self) -> tuple[str, ...]:
        """Registered names (no aliases), in registration order."""
        return tuple(self._factories)

    def aliases(self) -> dict[str, str]:
        """Every alias key mapped to the name it stands for (registered names left out)."""
        return {key: name for key, name in self._keys.items() if key != self._normalise(name)}

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self._normalise(name) in self._keys

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)

    def __len__(self) -> int:
        return len(self._factories)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"
