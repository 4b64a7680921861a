"""A headless viser tab: a websocket client of viser's own protocol, for tests and ``bench/``.

It connects the way the browser does (subprotocol ``viser-v<version>``,
a first camera message, after which the server counts it as a client and
builds its per-tab controls), decodes every frame (zstd-compressed msgpack,
raw buffers after it) in a reader thread, and keeps the GUI elements it was
sent (shared and its own per-tab copies) with their props and values. It can
type into a field or click a button by label, as the browser would (one
``GuiUpdateMessage``), including on a disabled element (the browser would
not: that is how a crafted client is simulated).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

CAMERA = {
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (0.0, 0.0, 10.0),
    "fov": 1.0,
    "near": 0.01,
    "far": 1000.0,
    "image_height": 900,
    "image_width": 1500,
    "look_at": (0.0, 0.0, 0.0),
    "up_direction": (0.0, 0.0, 1.0),
}


@dataclass
class Element:
    """One GUI element as this tab knows it."""

    uuid: str
    kind: str
    props: dict[str, Any]
    value: Any = None
    updated: float = field(default_factory=time.monotonic)
    """Monotonic time of the last message about it."""

    @property
    def label(self) -> str | None:
        return self.props.get("label")

    @property
    def disabled(self) -> bool:
        return bool(self.props.get("disabled", False))


def decode_frame(frame: bytes) -> list[dict[str, Any]]:
    """The messages of one server frame (binary buffers are left out)."""
    import msgpack
    import zstandard

    size = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + size])
    doc = msgpack.unpackb(inner, raw=False, strict_map_key=False)
    return list(doc.get("messages", []))


class WsTab:
    """One headless tab on a running console (see the module doc); ``close()`` when done."""

    def __init__(self, url: str, *, timeout_s: float = 120.0) -> None:
        import viser
        from websockets.sync.client import connect

        self.ws = connect(
            url.replace("http://", "ws://"), subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None, open_timeout=timeout_s,
        )  # fmt: skip
        self.elements: dict[str, Element] = {}
        self.notifications: list[dict[str, Any]] = []
        self.frames = 0
        self.bytes = 0
        self._lock = threading.Condition()
        self._listeners: list[Callable[[dict[str, Any], float], None]] = []
        self._closed = False
        self.error: BaseException | None = None
        self._reader = threading.Thread(target=self._read, name="ws-tab", daemon=True)
        self._reader.start()
        self.send("ViewerCameraMessage", **CAMERA)

    # ------------------------------------------------------------- sending
    def send(self, kind: str, **fields: Any) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode({"type": kind, **fields}))

    def update(self, label: str, value: Any, *, kind: str | None = None) -> Element:
        """Set the element labelled ``label`` to ``value`` (typing, choosing), as the browser does."""
        element = self.find(label, kind=kind)
        self.send("GuiUpdateMessage", uuid=element.uuid, updates={"value": value})
        with self._lock:
            element.value = value  # what the page's input now shows
        return element

    def click(self, label: str) -> Element:
        """Click the button labelled ``label`` (also when it is disabled: a crafted client)."""
        element = self.find(label, kind="GuiButtonMessage")
        self.send("GuiUpdateMessage", uuid=element.uuid, updates={"value": True})
        return element

    # ------------------------------------------------------------ receiving
    def find(self, label: str, *, kind: str | None = None, timeout_s: float = 60.0) -> Element:
        """The element labelled ``label`` (waits for it to arrive)."""
        found = self.wait(
            lambda: next(
                (e for e in self.elements.values() if e.label == label and (kind is None or e.kind == kind)),
                None,
            ),
            timeout_s=timeout_s,
            what=f"a GUI element labelled {label!r}",
        )
        assert isinstance(found, Element)
        return found

    def wait(self, predicate: Callable[[], Any], *, timeout_s: float = 60.0, what: str = "condition") -> Any:
        """Wait until ``predicate()`` (checked whenever a frame arrives) is truthy; return it."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while True:
                value = predicate()
                if value:
                    return value
                if self.error is not None:
                    raise AssertionError(f"tab closed while waiting for {what}: {self.error!r}")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"timed out waiting for {what}")
                self._lock.wait(min(left, 0.5))

    def on_message(self, callback: Callable[[dict[str, Any], float], None]) -> None:
        """Call ``callback(message, monotonic receive time)`` for every message (in the reader thread)."""
        self._listeners.append(callback)

    def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            while not self._closed:
                try:
                    frame = self.ws.recv(timeout=0.5)
                except TimeoutError:
                    continue
                now = time.monotonic()
                assert isinstance(frame, bytes)
                messages = decode_frame(frame)
                with self._lock:
                    self.frames += 1
                    self.bytes += len(frame)
                    for m in messages:
                        self._apply(m, now)
                    self._lock.notify_all()
                for m in messages:
                    for cb in list(self._listeners):
                        cb(m, now)
        except ConnectionClosed as exc:
            if not self._closed:
                self.error = exc
        except Exception as exc:  # a decoding bug must fail the test, not hang it
            self.error = exc
        finally:
            with self._lock:
                self._lock.notify_all()

    def _apply(self, m: dict[str, Any], now: float) -> None:
        kind = str(m.get("type", ""))
        if kind.startswith("Gui") and "uuid" in m and isinstance(m.get("props"), dict):
            self.elements[m["uuid"]] = Element(m["uuid"], kind, dict(m["props"]), m.get("value"), now)
        elif kind == "GuiUpdateMessage":
            element = self.elements.get(m.get("uuid", ""))
            if element is not None:
                updates = dict(m.get("updates", {}))
                if "value" in updates:
                    element.value = updates.pop("value")
                element.props.update(updates)
                element.updated = now
        elif kind == "GuiRemoveMessage":
            self.elements.pop(m.get("uuid", ""), None)
        elif kind == "NotificationShowMessage":
            self.notifications.append(m)

    def close(self) -> None:
        self._closed = True
        try:
            self.ws.close()
        finally:
            self._reader.join(5.0)
