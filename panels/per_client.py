"""Per-tab copies of the console's operator inputs, enabled only in tabs whose role allows them.

A viser input added with ``server.gui`` is one element shared by every
tab: its ``disabled`` flag is the same everywhere, and a value a tab sends
is copied to every other tab before any callback of ours runs. So inputs
that change the shared voyage (what-if fields, Replan, scenarios,
recordings, pins) are built once per tab with ``client.gui``, inside the
shared folder, by :class:`TabInputs`:

* each copy is disabled in a viewer's tab and enabled in an operator's,
  and follows the tab's role when it signs in or out;
* an event from a tab whose role does not allow the element's action (a
  crafted message: the browser does not send events of disabled inputs)
  is refused: the copy is set back, the tab gets a notification, the audit
  trail a line (at most one of each per tab and action every
  :data:`REFUSAL_INTERVAL_S`); the session refuses it again on its own
  (:meth:`~mute_console.console.session.ConsoleSession.authorize`);
* a tab's events on one element reach the callbacks at most every
  :data:`EVENT_INTERVAL_S`, the last one winning (callbacks read the copy's
  value when they run). The events are booked on viser's event loop and the
  callbacks run in one thread (:class:`Later`), so a tab that floods the
  server with updates costs one callback per element per interval, not a
  thread-pool task per message;
* what code sets on a :class:`TabElement` (``value``, ``disabled``,
  ``options``...) goes to every copy and to the copies of tabs that
  connect later; it does not call the element's callbacks (only a tab's
  own change does).

Per-tab copies live and die with their tab (viser builds client state again
on every connection).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import threading
import time
from collections.abc import Callable, Hashable
from typing import Any, Literal

import viser
from viser._messages import GuiUpdateMessage

from mute_console.console.access import Access, Role
from mute_console.console.audit import Client

log = logging.getLogger(__name__)

Build = Callable[[viser.GuiApi], Any]

NoticeColour = Literal["gray", "red", "green", "blue", "yellow", "orange"]
"""Colours of a tab's notifications."""
"""Makes one copy of an element with a tab's ``client.gui`` (``lambda gui: gui.add_text(...)``)."""

EVENT_INTERVAL_S = 0.1
"""A tab's events on one element are handled at most this often (s); the last one wins."""
REFUSAL_INTERVAL_S = 5.0
"""At most one refusal notification and audit line per tab and action this often (s)."""
FLOOD_RATE_PER_S = 200.0
FLOOD_BURST = 600.0
"""A tab may send GUI updates at :data:`FLOOD_RATE_PER_S` on average with bursts of
:data:`FLOOD_BURST` (a slider drag sends about 60 a second); beyond that it is disconnected."""


class FloodGuard:
    """Counts one tab's GUI update messages on viser's event loop; a tab over its budget is disconnected.

    viser reads every tab's messages on one event loop, so a tab that sends
    updates as fast as its socket takes them (thousands a second) delays
    every other tab's messages by seconds (``bench/bench_console_load.py``).
    A token bucket (:data:`FLOOD_RATE_PER_S`, :data:`FLOOD_BURST`) lets any
    person's use through; a script or a runaway page that exceeds it has its
    connection closed (code 1008) and an audit line. A browser reconnects
    as a new tab (a viewer, unless its session key signs it in again).
    """

    def __init__(self, hub: TabInputs, client: viser.ClientHandle) -> None:
        self.hub = hub
        self.client_id = client.client_id
        self.tokens = FLOOD_BURST
        self.stamp = time.monotonic()
        self.count = 0
        self.tripped = False
        client._websock_connection.register_handler(GuiUpdateMessage, self._on_update)

    async def _on_update(self, _client_id: int, _message: Any) -> None:
        now = time.monotonic()
        self.tokens = min(FLOOD_BURST, self.tokens + (now - self.stamp) * FLOOD_RATE_PER_S)
        self.stamp = now
        self.tokens -= 1.0
        self.count += 1
        if self.tokens >= 0.0 or self.tripped:
            return
        self.tripped = True
        self.hub.disconnect(self.client_id, f"flooded the console: {self.count} GUI messages")


class Later:
    """One thread running delayed calls by key: a new call for a key replaces its pending one."""

    def __init__(self, name: str = "mute-tab-events") -> None:
        self._cond = threading.Condition()
        self._calls: dict[Hashable, tuple[float, Callable[[], None]]] = {}
        self._heap: list[tuple[float, int, Hashable]] = []
        self._seq = itertools.count()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def call(self, key: Hashable, when: float, fn: Callable[[], None]) -> None:
        """Run ``fn`` at monotonic time ``when`` (replacing ``key``'s pending call)."""
        with self._cond:
            self._calls[key] = (when, fn)
            heapq.heappush(self._heap, (when, next(self._seq), key))
            self._cond.notify()

    def replace(self, key: Hashable, fn: Callable[[], None]) -> bool:
        """Swap the function of ``key``'s pending call, keeping its time; False if none is pending."""
        with self._cond:
            if key not in self._calls:
                return False
            self._calls[key] = (self._calls[key][0], fn)
            return True

    def cancel(self, key: Hashable) -> None:
        with self._cond:
            self._calls.pop(key, None)

    def cancel_where(self, predicate: Callable[[Hashable], bool]) -> None:
        with self._cond:
            for key in [k for k in self._calls if predicate(k)]:
                del self._calls[key]

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._calls.clear()
            self._cond.notify()
        self._thread.join(5.0)

    def _stale(self, entry: tuple[float, int, Hashable]) -> bool:
        call = self._calls.get(entry[2])
        return call is None or call[0] != entry[0]

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._closed:
                    now = time.monotonic()
                    while self._heap and self._stale(self._heap[0]):
                        heapq.heappop(self._heap)  # replaced or cancelled
                    if self._heap and self._heap[0][0] <= now:
                        _when, _seq, key = heapq.heappop(self._heap)
                        _t, fn = self._calls.pop(key)
                        break
                    self._cond.wait(self._heap[0][0] - now if self._heap else None)
                else:
                    return
            try:
                fn()
            except Exception:
                log.exception("delayed console call failed")


class TabElement:
    """One input (or display) with a copy per tab; see the module doc."""

    def __init__(
        self,
        hub: TabInputs,
        folder: Any,
        build: Build,
        action: str | None,
        mirror: bool,
        initial: dict[str, Any],
    ) -> None:
        self.hub = hub
        self.folder = folder
        self.build = build
        self.action = action
        self.mirror = mirror
        self.copies: dict[int, Any] = {}
        self.props: dict[str, Any] = {}
        self._initial = dict(initial)
        self._callbacks: list[tuple[str, Callable[[viser.GuiEvent], None]]] = []

    # ------------------------------------------------------------ shared props
    @property
    def value(self) -> Any:
        """The shared value: what code last set, or an allowed tab last chose (``mirror``)."""
        return self.props.get("value", self._initial.get("value"))

    @value.setter
    def value(self, value: Any) -> None:
        self.set(value=value)

    @property
    def disabled(self) -> bool:
        return bool(self.props.get("disabled", self._initial.get("disabled", False)))

    @disabled.setter
    def disabled(self, disabled: bool) -> None:
        self.set(disabled=bool(disabled))

    def set(self, **props: Any) -> None:
        """Set props on every copy (and on the copies of tabs that connect later)."""
        with self.hub.lock:
            self.props.update(props)
            copies = list(self.copies.items())
        for cid, handle in copies:
            self._apply(cid, handle, props)

    def set_copy(self, client: Client, **props: Any) -> None:
        """Set props on tab ``client``'s copy only (nothing if it has none, or it is closing)."""
        handle = self.of(client)
        if handle is not None and isinstance(client, int):
            self._apply(client, handle, props)

    @property
    def options(self) -> Any:
        """The shared options of a dropdown (None if code never set them)."""
        return self.props.get("options")

    def of(self, client: Client) -> Any:
        """The copy of tab ``client`` (None if it has none)."""
        return self.copies.get(client) if isinstance(client, int) else None

    def value_of(self, client: Client) -> Any:
        """What tab ``client``'s copy holds (the shared value without a copy)."""
        handle = self.of(client)
        return handle.value if handle is not None else self.value

    def items(self) -> list[tuple[int, Any]]:
        with self.hub.lock:
            return list(self.copies.items())

    # --------------------------------------------------------------- callbacks
    def on_update(self, callback: Callable[[viser.GuiEvent], None]) -> Callable[[viser.GuiEvent], None]:
        """Call ``callback(event)`` when an allowed tab changes its copy (``event.client_id``: which)."""
        self._add_callback("update", callback)
        return callback

    def on_click(self, callback: Callable[[viser.GuiEvent], None]) -> Callable[[viser.GuiEvent], None]:
        """Call ``callback(event)`` when an allowed tab clicks its copy (a button)."""
        self._add_callback("click", callback)
        return callback

    def _add_callback(self, kind: str, callback: Callable[[viser.GuiEvent], None]) -> None:
        with self.hub.lock:
            self._callbacks.append((kind, callback))
            copies = list(self.copies.values())
        for handle in copies:
            self._hook(handle, kind, callback)

    def _hook(self, handle: Any, kind: str, callback: Callable[[viser.GuiEvent], None]) -> None:
        def handle_event(event: viser.GuiEvent) -> None:
            cid = event.client_id
            if self.action is not None and not self.hub.access.allows(cid, self.action):
                self.hub.refuse(event, self)
                return
            if self.mirror and kind == "update":
                self._mirror(cid, handle.value)
            callback(event)

        async def guarded(event: viser.GuiEvent) -> None:  # on viser's event loop: only books the call
            if event.client_id is None:  # our own update (``value`` set by code): not a tab's request
                return
            self.hub.throttle((id(self), id(callback), event.client_id), lambda: handle_event(event))

        (handle.on_click if kind == "click" else handle.on_update)(guarded)

    def _mirror(self, source: Client, value: Any) -> None:
        with self.hub.lock:
            self.props["value"] = value
            others = [(c, h) for c, h in self.copies.items() if c != source]
        for cid, handle in others:
            self._apply(cid, handle, {"value": value})

    # ------------------------------------------------------------------ copies
    def _effective(self, cid: int, props: dict[str, Any]) -> dict[str, Any]:
        out = dict(props)
        if "disabled" in out or self.action is not None:
            base = bool(out.get("disabled", self.disabled))
            out["disabled"] = base or not self.hub.allowed(cid, self.action)
        return out

    def _apply(self, cid: int, handle: Any, props: dict[str, Any]) -> None:
        for name, value in self._effective(cid, props).items():
            try:
                if getattr(handle, name) != value:
                    setattr(handle, name, value)
            except Exception:  # a tab closing while we update it
                log.debug("update of tab %s failed", cid, exc_info=True)

    def _add_copy(self, client: viser.ClientHandle) -> None:
        if self.folder is not None:
            with self.folder:
                handle = self.build(client.gui)
        else:
            handle = self.build(client.gui)
        self.copies[client.client_id] = handle
        for kind, callback in self._callbacks:
            self._hook(handle, kind, callback)
        self._apply(client.client_id, handle, self.props)
        if self.action is not None and "disabled" not in self.props:
            self._apply(client.client_id, handle, {"disabled": self.disabled})

    def _role_changed(self, cid: int) -> None:
        handle = self.copies.get(cid)
        if handle is not None and self.action is not None:
            self._apply(cid, handle, {"disabled": self.disabled})


def _of_tab(key: Hashable, cid: int) -> bool:
    """Is ``key`` a pending call of tab ``cid`` (a throttled event, or a debounce keyed ``(name, cid)``)?"""
    if not isinstance(key, tuple):
        return False
    if len(key) == 3:
        return key[2] == cid
    return len(key) == 2 and key[0] == "debounce" and isinstance(key[1], tuple) and key[1][-1:] == (cid,)


class TabInputs:
    """The per-tab elements of one console (see the module doc); thread-safe."""

    def __init__(self, server: viser.ViserServer, access: Access, audit: Any = None) -> None:
        self.server = server
        self.access = access
        self.audit = audit
        self.lock = threading.RLock()
        self.elements: list[TabElement] = []
        self.clients: dict[int, viser.ClientHandle] = {}
        self._gone: set[int] = set()
        self._on_tab: list[Callable[[viser.ClientHandle], None]] = []
        self.later = Later()
        self._handled: dict[tuple[int, int, int], float] = {}
        self._tlock = threading.Lock()
        self._refused: dict[tuple[int, str], tuple[float, int]] = {}
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        access.on_change(self._role_changed)

    def allowed(self, client: Client, action: str | None) -> bool:
        return action is None or self.access.allows(client, action)

    def add(
        self,
        folder: Any,
        build: Build,
        *,
        action: str | None = None,
        mirror: bool = False,
        value: Any = None,
        disabled: bool = False,
    ) -> TabElement:
        """A new per-tab element built by ``build(gui)`` inside ``folder`` (a server folder, or None).

        ``value`` and ``disabled``: what ``build`` gives a copy (the shared
        value until code or a mirrored tab changes it).
        ``action``: the :class:`~mute_console.console.access.Access` action it
        takes (None: every tab may use it). ``mirror``: a value an allowed tab
        chooses becomes the shared value and shows in every other tab.
        Give ``build`` an explicit ``order=``: copies are made when a tab
        connects, later than the shared elements around them.
        """
        element = TabElement(self, folder, build, action, mirror, {"value": value, "disabled": disabled})
        with self.lock:
            self.elements.append(element)
            for client in list(self.clients.values()):
                self._safe_copy(element, client)
        return element

    def on_tab(self, callback: Callable[[viser.ClientHandle], None]) -> None:
        """Call ``callback(client)`` once a tab's copies are built (also for tabs already there)."""
        with self.lock:
            self._on_tab.append(callback)
            clients = list(self.clients.values())
        for client in clients:
            callback(client)

    def notify(self, client: Client, title: str, body: str, color: NoticeColour = "yellow") -> None:
        """A notification in one tab only."""
        handle = self.clients.get(client) if isinstance(client, int) else None
        if handle is None:
            return
        try:
            handle.add_notification(title, body, color=color, auto_close_seconds=8.0)
        except Exception:
            log.debug("notification to tab %s failed", client, exc_info=True)

    def throttle(self, key: tuple[int, int, int], fn: Callable[[], None]) -> None:
        """Run ``fn`` in the :attr:`later` thread, at most once per :data:`EVENT_INTERVAL_S` for ``key``.

        Called on viser's event loop for every event a tab sends, so it only
        books the call: the last ``fn`` booked within an interval is the one run.
        """
        if self.later.replace(key, fn):
            return
        now = time.monotonic()
        with self._tlock:
            last = self._handled.get(key)
        when = now if last is None or now - last >= EVENT_INTERVAL_S else last + EVENT_INTERVAL_S

        def run() -> None:
            with self._tlock:
                self._handled[key] = time.monotonic()
            fn()

        self.later.call(key, when, run)

    def debounce(self, key: Hashable, delay_s: float, fn: Callable[[], None]) -> None:
        """Run ``fn`` ``delay_s`` after the last call for ``key`` (typing settles)."""
        self.later.call(("debounce", key), time.monotonic() + delay_s, fn)

    def cancel(self, key: Hashable) -> None:
        """Drop ``key``'s pending :meth:`debounce` call."""
        self.later.cancel(("debounce", key))

    def refuse(self, event: viser.GuiEvent, element: TabElement) -> None:
        """A tab used an element its role does not allow: set its copy back, tell it, audit it."""
        cid = event.client_id
        if cid is None:
            return
        handle = element.of(cid)
        if handle is not None:
            element._apply(cid, handle, {"value": element.value} if element.value is not None else {})
            element._role_changed(cid)
        action = element.action or ""
        now = time.monotonic()
        with self.lock:
            at, suppressed = self._refused.get((cid, action), (-REFUSAL_INTERVAL_S, 0))
            if now - at < REFUSAL_INTERVAL_S:
                self._refused[(cid, action)] = (at, suppressed + 1)
                return
            self._refused[(cid, action)] = (now, 0)
        more = f" (and {suppressed} more since the last)" if suppressed else ""
        if self.audit is not None:
            self.audit.record(cid, action, "refused", self.access.refusal(action) + more)
        self.notify(cid, "Viewer", self.access.refusal(action))

    def disconnect(self, client: int, why: str) -> None:
        """Close tab ``client``'s connection (from viser's event loop) and say why in the audit trail.

        viser has no public call to drop one tab: this closes the websocket of
        its (private) server, and only logs if that is not there.
        """
        import asyncio

        live = getattr(getattr(self.server, "_websock_server", None), "_live_connections", None)
        connection = live.get(client) if isinstance(live, dict) else None
        if connection is not None:
            asyncio.get_running_loop().create_task(connection.close(1008, "too many GUI messages"))
        outcome = "disconnected" if connection is not None else "could not be disconnected"
        log.warning("tab %s %s: %s", client, outcome, why)
        if self.audit is not None:
            audit = self.audit
            record = lambda: audit.record(client, "flood", outcome, why)  # noqa: E731
            self.later.call(("flood", client), time.monotonic(), record)

    def close(self) -> None:
        """Stop the delayed calls."""
        self.later.close()

    # ------------------------------------------------------------------- tabs
    def _safe_copy(self, element: TabElement, client: viser.ClientHandle) -> None:
        try:
            element._add_copy(client)
        except Exception:
            log.exception("cannot build the controls of tab %s", client.client_id)

    def _connect(self, client: viser.ClientHandle) -> None:
        with self.lock:
            if client.client_id in self._gone:  # closed before we got here
                self._gone.discard(client.client_id)
                return
            self.clients[client.client_id] = client
            try:
                FloodGuard(self, client)
            except Exception:  # a viser without per-connection handlers: no flood guard
                log.warning("no flood guard for tab %s", client.client_id, exc_info=True)
            for element in self.elements:
                self._safe_copy(element, client)
            callbacks = list(self._on_tab)
        for cb in callbacks:
            try:
                cb(client)
            except Exception:
                log.exception("tab callback failed")

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self.lock:
            if self.clients.pop(client.client_id, None) is None:
                self._gone.add(client.client_id)
            for element in self.elements:
                element.copies.pop(client.client_id, None)
            cid = client.client_id
            with self._tlock:
                for handled in [k for k in self._handled if k[2] == cid]:
                    del self._handled[handled]
            for key in [k for k in self._refused if k[0] == cid]:
                del self._refused[key]
        self.later.cancel_where(lambda k: _of_tab(k, cid))
        self.access.forget(client.client_id)

    def _role_changed(self, client: Client, _role: Role) -> None:
        if not isinstance(client, int):
            return
        with self.lock:
            elements = list(self.elements)
        for element in elements:
            element._role_changed(client)
