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
  trail a line; the session refuses it again on its own
  (:meth:`~mute_console.console.session.ConsoleSession.authorize`);
* what code sets on a :class:`TabElement` (``value``, ``disabled``,
  ``options``...) goes to every copy and to the copies of tabs that
  connect later; it does not call the element's callbacks (only a tab's
  own change does).

Per-tab copies live and die with their tab (viser builds client state again
on every connection).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

import viser

from mute_console.console.access import Access, Role
from mute_console.console.audit import Client

log = logging.getLogger(__name__)

Build = Callable[[viser.GuiApi], Any]
"""Makes one copy of an element with a tab's ``client.gui`` (``lambda gui: gui.add_text(...)``)."""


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
        def guarded(event: viser.GuiEvent) -> None:
            cid = event.client_id
            if cid is None:  # our own update (``value`` set by code): not a tab's request
                return
            if self.action is not None and not self.hub.access.allows(cid, self.action):
                self.hub.refuse(event, self)
                return
            if self.mirror and kind == "update":
                self._mirror(cid, handle.value)
            callback(event)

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

    def notify(self, client: Client, title: str, body: str, color: str = "yellow") -> None:
        """A notification in one tab only."""
        handle = self.clients.get(client) if isinstance(client, int) else None
        if handle is None:
            return
        try:
            handle.add_notification(title, body, color=color, auto_close_seconds=8.0)  # type: ignore[arg-type]
        except Exception:
            log.debug("notification to tab %s failed", client, exc_info=True)

    def refuse(self, event: viser.GuiEvent, element: TabElement) -> None:
        """A tab used an element its role does not allow: set its copy back, tell it, audit it."""
        cid = event.client_id
        handle = element.of(cid)
        if handle is not None:
            element._apply(cid, handle, {"value": element.value} if element.value is not None else {})
            element._role_changed(cid)
        action = element.action or ""
        if self.audit is not None:
            self.audit.record(cid, action, "refused", self.access.refusal(action))
        self.notify(cid, "Viewer", self.access.refusal(action))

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
        self.access.forget(client.client_id)

    def _role_changed(self, client: Client, _role: Role) -> None:
        if not isinstance(client, int):
            return
        with self.lock:
            elements = list(self.elements)
        for element in elements:
            element._role_changed(client)
