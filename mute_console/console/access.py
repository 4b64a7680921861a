"""Who may change the console: the operator token, the operator and viewer roles, the token file.

Without a token every tab is an operator (the console binds 127.0.0.1 by
default). With ``mute serve --token-file F`` every tab starts as a
**viewer**: it watches, scrubs the timeline and changes its own view, but
what-if settings (speed orders included), Replan, Cancel, the ETA
trade-off, scenarios, recordings and pins need the **operator** role, which
a tab gets by presenting the token (the Access panel). :class:`Access`
holds the roles, checks tokens in constant time and throttles wrong
guesses; :meth:`Access.allows` is what the session asks before every
change, so a refusal does not depend on a disabled button.

A signed-in tab gets a random session key (never the token) that its
browser keeps, so a reload or a reconnect stays signed in until Sign out or
a server restart. Nothing here imports viser.
"""

from __future__ import annotations

import hmac
import logging
import secrets
import stat
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from mute_console.console.audit import Client
from mute_console.errors import MuteError
from mute_console.outputs import short

log = logging.getLogger(__name__)

Role = Literal["operator", "viewer"]

OPERATOR_ACTIONS: dict[str, str] = {
    "what-if": "change the what-if settings",
    "replan": "replan",
    "cancel": "cancel a replan",
    "scenario": "load a scenario",
    "replay": "open a recording",
    "pin": "pin a plan",
    "trade-off": "compute the ETA trade-off",
    "plan-eta": "plan an ETA from the trade-off",
}
"""Actions that change the shared voyage: operator only (the words say what was refused)."""

VIEWER_ACTIONS: frozenset[str] = frozenset({"scrub", "view"})
"""Actions every tab may take: move the timeline, play it, change the view."""

MAX_TOKEN_CHARS = 1024
SHORT_TOKEN_CHARS = 16
"""A token shorter than this is accepted with a warning (easy to guess)."""


class AccessDenied(MuteError):
    """A viewer asked for an operator action."""


@dataclass(frozen=True)
class SignIn:
    """The outcome of presenting a token: ``ok``, and a sentence for the tab."""

    ok: bool
    message: str
    key: str | None = None
    """On success, the session key the tab's browser keeps (see the module doc)."""


def read_token_file(path: str | Path, option: str = "--token-file") -> tuple[str, list[str]]:
    """The token in ``path`` (its one line, surrounding blanks dropped) and warnings to print.

    MuteError (one plain line) if the file is missing, not a regular file,
    unreadable, not UTF-8 text, empty, longer than one line or than
    :data:`MAX_TOKEN_CHARS`. Warnings: the file can be read by other users of
    this machine (group/other read bit), the token is short.
    """
    p = Path(path)
    name = short(str(path), 200)
    if not p.exists():
        raise MuteError(f"{option} {name}: no such file")
    if not p.is_file():
        raise MuteError(f"{option} {name}: not a regular file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise MuteError(f"{option} {name}: cannot read it ({exc.strerror or exc})") from None
    if len(raw) > 4 * MAX_TOKEN_CHARS:
        raise MuteError(
            f"{option} {name}: {len(raw)} bytes is not a token (at most {MAX_TOKEN_CHARS} characters)"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise MuteError(f"{option} {name}: not UTF-8 text; put the operator token on one line") from None
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    if not lines:
        raise MuteError(f"{option} {name}: the file is empty; put the operator token on its first line")
    if len(lines) > 1:
        raise MuteError(
            f"{option} {name}: {len(lines)} lines; the file must hold the token alone on one line"
        )
    token = lines[0]
    if len(token) > MAX_TOKEN_CHARS:
        raise MuteError(f"{option} {name}: the token is {len(token)} characters (at most {MAX_TOKEN_CHARS})")
    if not token.isprintable():
        raise MuteError(f"{option} {name}: the token has control characters; use printable text")
    warnings: list[str] = []
    mode = p.stat().st_mode
    if mode & (stat.S_IRGRP | stat.S_IROTH):
        warnings.append(
            f"{option} {name} can be read by other users of this machine "
            f"(mode {stat.S_IMODE(mode):o}); `chmod 600 {name}` keeps the token yours"
        )
    if len(token) < SHORT_TOKEN_CHARS:
        warnings.append(
            f"the operator token is {len(token)} characters: easy to guess; use {SHORT_TOKEN_CHARS} or more "
            "random ones (python3 -c 'import secrets; print(secrets.token_urlsafe(24))')"
        )
    return token, warnings


class Access:
    """Roles of the console's tabs (see the module doc); thread-safe.

    ``token`` None: an open console, every tab an operator. Requests not
    from a tab (``client`` None: the server, the live twin, tests) are always
    allowed. Wrong tokens: after ``max_failures`` in a row a tab waits
    ``lockout_s``; more than ``global_failures`` a minute across all tabs
    (a script opening new connections) stops every sign-in for ``lockout_s``.
    """

    def __init__(
        self,
        token: str | None = None,
        *,
        max_failures: int = 5,
        global_failures: int = 30,
        lockout_s: float = 30.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if token is not None and not token:
            raise MuteError("the operator token is empty")
        self._token = token.encode("utf-8") if token is not None else None
        self.max_failures = int(max_failures)
        self.global_failures = int(global_failures)
        self.lockout_s = float(lockout_s)
        self._clock = clock
        self._lock = threading.Lock()
        self._operators: set[Client] = set()
        self._failures: dict[Client, int] = {}
        self._locked_until: dict[Client, float] = {}
        self._recent_failures: list[float] = []
        self._all_locked_until = 0.0
        self._keys: dict[str, float] = {}
        self._key_of: dict[Client, str] = {}
        self._listeners: list[Callable[[Client, Role], None]] = []

    @property
    def open(self) -> bool:
        """True without a token: every tab is an operator."""
        return self._token is None

    def role(self, client: Client) -> Role:
        if client is None or self._token is None:
            return "operator"
        with self._lock:
            return "operator" if client in self._operators else "viewer"

    def allows(self, client: Client, action: str) -> bool:
        """May ``client`` take ``action`` (a key of :data:`OPERATOR_ACTIONS` or :data:`VIEWER_ACTIONS`)?"""
        if action in VIEWER_ACTIONS:
            return True
        if action not in OPERATOR_ACTIONS:
            raise ValueError(f"unknown console action {action!r}")
        return self.role(client) == "operator"

    def refusal(self, action: str) -> str:
        """The sentence a viewer gets for ``action``."""
        what = OPERATOR_ACTIONS.get(action, action)
        return f"this tab is a viewer: to {what}, sign in with the operator token (Access panel)"

    def check(self, client: Client, action: str) -> None:
        """AccessDenied unless ``client`` may take ``action``."""
        if not self.allows(client, action):
            raise AccessDenied(self.refusal(action))

    # ------------------------------------------------------------- sign in
    def sign_in(self, client: Client, token: str) -> SignIn:
        """Present ``token`` for ``client``: operator on a match (constant-time compare), else a refusal."""
        if self._token is None:
            return SignIn(True, "this console is open: every tab is an operator")
        now = self._clock()
        with self._lock:
            if now < self._all_locked_until:
                return SignIn(
                    False,
                    f"too many wrong tokens from all tabs: try again in {self._all_locked_until - now:.0f} s",
                )
            if now < self._locked_until.get(client, 0.0):
                return SignIn(
                    False, f"too many wrong tokens: try again in {self._locked_until[client] - now:.0f} s"
                )
        typed = token.strip().encode("utf-8", "replace")
        ok = hmac.compare_digest(typed, self._token)
        with self._lock:
            if not ok:
                n = self._failures.get(client, 0) + 1
                self._failures[client] = n
                self._recent_failures = [t for t in self._recent_failures if now - t < 60.0] + [now]
                if len(self._recent_failures) > self.global_failures:
                    self._all_locked_until = now + self.lockout_s
                if n >= self.max_failures:
                    self._locked_until[client] = now + self.lockout_s
                    self._failures[client] = 0
                    return SignIn(False, f"wrong token ({n} in a row): wait {self.lockout_s:.0f} s")
                return SignIn(False, "wrong token: this tab stays a viewer")
            self._failures.pop(client, None)
            key = self._issue_key(client)
        self._set_role(client, "operator")
        return SignIn(True, "signed in: this tab is an operator", key)

    def resume(self, client: Client, key: str | None) -> bool:
        """Operator again from a session key a signed-in tab's browser kept; False if it is not one."""
        if self._token is None or not key:
            return self._token is None
        with self._lock:
            known = any(hmac.compare_digest(key.encode(), k.encode()) for k in self._keys)
            if not known:
                return False
            self._key_of[client] = key
        self._set_role(client, "operator")
        return True

    def sign_out(self, client: Client) -> None:
        """Back to viewer; the tab's session key stops working (in every tab that holds it)."""
        with self._lock:
            key = self._key_of.pop(client, None)
            if key is not None:
                self._keys.pop(key, None)
                dropped = [c for c, k in self._key_of.items() if k == key]
                for c in dropped:
                    self._key_of.pop(c, None)
            else:
                dropped = []
        for c in [client, *dropped]:
            self._set_role(c, "viewer")

    def forget(self, client: Client) -> None:
        """A tab closed: drop its role and counters (its session key stays valid for its reload)."""
        with self._lock:
            self._operators.discard(client)
            self._key_of.pop(client, None)
            self._failures.pop(client, None)
            self._locked_until.pop(client, None)

    def on_change(self, callback: Callable[[Client, Role], None]) -> None:
        """Call ``callback(client, role)`` whenever a tab's role changes."""
        self._listeners.append(callback)

    def _issue_key(self, client: Client) -> str:
        key = self._key_of.get(client) or secrets.token_urlsafe(32)
        self._keys[key] = self._clock()
        self._key_of[client] = key
        return key

    def _set_role(self, client: Client, role: Role) -> None:
        with self._lock:
            before = client in self._operators
            if role == "operator":
                self._operators.add(client)
            else:
                self._operators.discard(client)
            changed = before != (role == "operator")
            listeners = list(self._listeners)
        if not changed:
            return
        for cb in listeners:
            try:
                cb(client, role)
            except Exception:
                log.exception("access listener failed")
