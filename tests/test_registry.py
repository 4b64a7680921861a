"""The one registry behind propagation models, source-level models and TL fields."""

from __future__ import annotations

import pytest

from mute_console.errors import MuteError
from mute_console.registry import Registry, UnknownNameError


class _Thing:
    def __init__(self, size: float = 1.0) -> None:
        self.size = size


def test_get_builds_a_new_object_from_the_factory_with_the_options() -> None:
    things = Registry[_Thing]("thing", normalise=str.lower)
    things.register("Box", _Thing, aliases=("crate",))
    a, b = things.get("box"), things.get("CRATE", size=2.0)
    assert isinstance(a, _Thing) and a is not things.get("Box")
    assert (a.size, b.size) == (1.0, 2.0)
    assert things.names() == ("Box",) and things.canonical("crate") == "Box"
    assert "crate" in things and "lid" not in things and list(things) == ["Box"] and len(things) == 1
    assert things.aliases() == {"crate": "Box"}


def test_unknown_name_is_a_one_line_mute_error_and_a_key_error() -> None:
    things = Registry[_Thing]("thing")
    things.register("box", _Thing)
    things.register("bag", _Thing)
    with pytest.raises(UnknownNameError) as info:
        things.get("lid")
    assert isinstance(info.value, MuteError) and isinstance(info.value, KeyError)
    assert str(info.value) == "unknown thing 'lid'; choose one of box, bag"


def test_a_name_or_alias_is_taken_once() -> None:
    things = Registry[_Thing]("thing")
    things.register("box", _Thing, aliases=("crate",))
    things.register("box", _Thing)  # the same factory again: no-op
    with pytest.raises(ValueError, match="already registered"):
        things.register("box", lambda: _Thing())
    with pytest.raises(ValueError, match="already names"):
        things.register("bag", _Thing, aliases=("crate",))
    assert things.names() == ("box",)


def test_the_three_registries_share_one_semantics(tmp_path: object) -> None:
    from mute_console.acoustics import source_levels, tl_field
    from mute_console.acoustics.propagation import base

    for registry in (base.MODELS, source_levels.MODELS, tl_field.FIELDS):
        assert isinstance(registry, Registry)
        with pytest.raises(UnknownNameError, match="choose one of"):
            registry.get("no-such-name")
    # classes as factories: a new instance per lookup
    assert base.MODELS.get("analytic") is not base.MODELS.get("analytic")
    assert source_levels.get_model("ross") is not source_levels.get_model("ross")
    assert tl_field.field_by_name("analytic") is not tl_field.field_by_name("analytic")
