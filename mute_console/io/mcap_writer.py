"""Record a twin run to MCAP: every topic, ROS 2 schemas (``ros2msg``), CDR messages.

:class:`McapRecorder` subscribes to a :class:`~mute_console.sim.state.TwinState`
and writes each change as the ROS 2 messages of :mod:`mute_console.sim.messages`,
CDR-serialised in pure Python (no rclpy) by an encoder compiled from the
schema (:mod:`mute_console.io.cdr`, byte-identical to ``mcap-ros2-support``'s
generic encoder, which the tests check it against), so Foxglove, ``ros2 bag``
and any MCAP reader open the file. Schemas are the full
``.msg`` definitions of the installed ROS 2 Jazzy message packages with their
dependencies appended in the standard ``MSG: pkg/Type`` blocks, as rosbag2
writes them.

Safety: the file is written to ``PATH.partial`` and moved onto ``PATH`` only
when the recorder closes after a run that reached its end (``complete: true``
in the ``mute.summary`` record). A run stopped early (Ctrl-C, SIGTERM, an
error) is closed as a valid MCAP file with ``complete: false`` and the reason,
and stays under the ``.partial`` name, so a previous ``PATH`` is never
replaced by a partial run. A write error (full or read-only disk) stops the
recording and calls :attr:`McapRecorder.on_error` once. Messages go into
small zstd chunks that are finished when full or at least every
``flush_interval_s`` of wall time and flushed to the OS, so the ``.partial``
file of a killed run is readable up to its last finished chunk (``mute
replay`` reports how much it recovered).

Log and publish times are simulation time (ns from departure), like every
header stamp. Run metadata (format, ENU origin, propagation, scenario, plan
summaries) goes in MCAP metadata records named ``mute``, ``mute.scenario``
and ``mute.plan``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mute_console import __version__
from mute_console.errors import MuteError
from mute_console.sim import messages as m
from mute_console.sim.state import TwinState

log = logging.getLogger(__name__)

RECORDING_FORMAT = "mute-twin-recording"
RECORDING_FORMAT_VERSION = "1"
DEFAULT_CHUNK_SIZE = 128 * 1024
"""Uncompressed bytes per MCAP chunk: a killed run loses at most this much."""
PARTIAL_SUFFIX = ".partial"
_PRIMITIVES = frozenset(
    {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
        "int64", "uint64", "string", "wstring",
    }
)  # fmt: skip
_SEPARATOR = "=" * 80


# ---------------------------------------------------------------- ros2msg schemas
def _share_dirs() -> list[Path]:
    """Where installed ROS 2 packages keep ``share/<pkg>/msg/*.msg``: the venv, then AMENT_PREFIX_PATH."""
    prefixes = [Path(sys.prefix), Path(sys.base_prefix)]
    prefixes += [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    out: list[Path] = []
    for prefix in prefixes:
        share = prefix / "share"
        if share.is_dir() and share not in out:
            out.append(share)
    return out


def _msg_file(pkg: str, name: str) -> Path:
    for share in _share_dirs():
        path = share / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    raise MuteError(
        f"ROS 2 message definition {pkg}/msg/{name} not found under {', '.join(map(str, _share_dirs()))}; "
        f"install the ros-jazzy-{pkg.replace('_', '-')} wheel"
    )


def _split_type(ros_type: str) -> tuple[str, str]:
    parts = ros_type.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise MuteError(f"not a ROS 2 message type: {ros_type!r} (expected pkg/msg/Type)")


def _field_types(text: str, pkg: str) -> list[tuple[str, str]]:
    """The non-primitive field types ``(pkg, Type)`` of a ``.msg`` text, in order of appearance."""
    out: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        type_token = line.split()[0]
        base = re.sub(r"\[.*\]$", "", type_token)
        base = re.sub(r"<=\d+$", "", base)
        if base in _PRIMITIVES:
            continue
        if "/" in base:
            dep_pkg, dep_name = _split_type(base)
        else:
            dep_pkg, dep_name = pkg, base
        if (dep_pkg, dep_name) not in out:
            out.append((dep_pkg, dep_name))
    return out


@lru_cache(maxsize=64)
def ros2msg_schema(ros_type: str) -> str:
    """The ``ros2msg`` schema of ``ros_type``: its ``.msg`` text, then every dependency once.

    Dependencies follow, depth first, each after a line of 80 ``=`` and a
    ``MSG: pkg/Type`` line (the rosbag2 / Foxglove convention).
    """
    pkg, name = _split_type(ros_type)
    top = _msg_file(pkg, name).read_text()
    seen: set[tuple[str, str]] = {(pkg, name)}
    blocks: list[str] = [top.rstrip("\n")]

    def visit(text: str, owner_pkg: str) -> None:
        for dep in _field_types(text, owner_pkg):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = _msg_file(*dep).read_text()
            blocks.append(f"{_SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{dep_text.rstrip(chr(10))}")
            visit(dep_text, dep[0])

    visit(top, pkg)
    return "\n".join(blocks) + "\n"


@lru_cache(maxsize=64)
def cdr_encoder(ros_type: str, fast: bool = True) -> Callable[[Any], bytes]:
    """A function turning a message dict of ``ros_type`` into ROS 2 CDR bytes (pure Python, no rclpy).

    ``fast``: the encoder compiled from the schema by :mod:`mute_console.io.cdr`
    (byte-identical, 5-25x faster); else ``mcap-ros2-support``'s generic one.
    """
    from mcap_ros2._dynamic import serialize_dynamic

    if fast:
        from mute_console.io.cdr import compile_encoder

        try:
            return compile_encoder(ros_type, ros2msg_schema(ros_type))
        except NotImplementedError:
            pass
    return serialize_dynamic(ros_type, ros2msg_schema(ros_type))[ros_type]


# ---------------------------------------------------------------- recorder
def partial_path(path: str | Path) -> Path:
    """The temporary name a recording is written under until it is complete: ``PATH.partial``."""
    p = Path(path)
    return p.with_name(p.name + PARTIAL_SUFFIX)


def _as_metadata(values: Mapping[str, Any]) -> dict[str, str]:
    """MCAP metadata maps strings to strings: JSON-encode anything else."""
    out: dict[str, str] = {}
    for key, value in values.items():
        out[str(key)] = value if isinstance(value, str) else json.dumps(value, default=_json_default)
    return out


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


class McapRecorder:
    """Record every topic of a :class:`TwinState` to an MCAP file while the context is open.

    ``metadata`` goes into the ``mute`` metadata record (give at least
    ``propagation``, the TL field's name, and ``voyage``, which voyage runs).
    ``every`` decimates topics: ``{"/whales/markers": 10}`` keeps one message
    in ten of that topic (the last one is always kept). ``chunk_size`` (bytes)
    and ``flush_interval_s`` (wall s) bound what a killed run loses.
    """

    def __init__(
        self,
        state: TwinState,
        path: str | Path,
        *,
        metadata: Mapping[str, Any] | None = None,
        every: Mapping[str, int] | None = None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval_s: float = 1.0,
    ) -> None:
        self.state = state
        self.path = Path(path)
        self.partial = partial_path(self.path)
        self.metadata = dict(metadata or {})
        self.every = {k: int(v) for k, v in (every or {}).items()}
        unknown = set(self.every) - {t.name for t in m.OUTPUT_TOPICS}
        if unknown:
            raise MuteError(f"cannot decimate unknown topic {sorted(unknown)[0]!r}")
        if any(v < 1 for v in self.every.values()):
            raise MuteError("decimation factors must be >= 1")
        self.chunk_size = int(chunk_size)
        self.flush_interval_s = float(flush_interval_s)
        self.message_counts: dict[str, int] = {t.name: 0 for t in m.OUTPUT_TOPICS}
        """Messages written per topic so far."""
        self._offered: dict[str, int] = {t.name: 0 for t in m.OUTPUT_TOPICS}
        self._held: dict[str, tuple[int, m.Message]] = {}
        """The newest message a decimated topic skipped, written on close so the last one is kept."""
        self._lock = threading.RLock()
        self._stream: IO[bytes] | None = None
        self._writer: Any = None
        self._channels: dict[str, int] = {}
        self._unsubscribe: list[Callable[[], None]] = []
        self._origin: tuple[float, float] | None = None
        self._last_flush = 0.0
        self._last_offset = 0
        self.closed = False
        self.run_complete = True
        """Set False by the caller when the run did not reach its end (the file is then partial)."""
        self.error: str | None = None
        """Why writing stopped (an OS error), or None."""
        self.on_error: Callable[[str], None] | None = None
        """Called once with :attr:`error` when a write fails (e.g. to stop the run)."""

    # ------------------------------------------------------------ lifecycle
    def __enter__(self) -> McapRecorder:
        self.open()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close(complete=self.run_complete)
        else:
            reason = "interrupted" if issubclass(exc_type, KeyboardInterrupt) else exc_type.__name__
            self.close(complete=False, reason=f"{reason} ({exc})" if str(exc) else reason)

    def open(self) -> None:
        """Create ``PATH.partial``, write header, schemas, channels and metadata, then subscribe."""
        try:
            self._open()
        except OSError as exc:
            if self._stream is not None:
                with contextlib.suppress(OSError):
                    self._stream.close()
            self.partial.unlink(missing_ok=True)
            self.closed = True
            raise MuteError(f"cannot write recording {self.path}: {exc.strerror or exc}") from None

    def _open(self) -> None:
        from mcap.writer import CompressionType, Writer

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = open(self.partial, "wb")  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise MuteError(f"cannot write recording {self.path}: {exc.strerror or exc}") from exc
        try:
            schemas = {spec.ros_type: ros2msg_schema(spec.ros_type) for spec in m.OUTPUT_TOPICS}
        except MuteError:
            self._stream.close()
            self.partial.unlink(missing_ok=True)
            raise
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library=f"mute {__version__}")
        schema_ids = {
            ros_type: self._writer.register_schema(ros_type, "ros2msg", text.encode())
            for ros_type, text in schemas.items()
        }
        for spec in m.OUTPUT_TOPICS:
            schema_id = schema_ids[spec.ros_type]
            self._channels[spec.name] = self._writer.register_channel(
                spec.name, "cdr", schema_id, {"frame_id": spec.frame_id, "units": spec.units}
            )
        s = self.state
        if s.scenario is not None:
            self._origin = m.enu_origin(s.scenario)
        info: dict[str, Any] = {
            "format": RECORDING_FORMAT,
            "format_version": RECORDING_FORMAT_VERSION,
            "mute_version": __version__,
            "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
            "time_base": "simulation time, ns from departure",
            "frame_enu": "UTM 10N offset from the departure point (m)",
            "decimation": self.every,
        }
        if self._origin is not None:
            info["enu_origin_utm_m"] = list(self._origin)
        info.update(self.metadata)
        self._writer.add_metadata("mute", _as_metadata(info))
        self._last_flush = time.monotonic()
        # What the state holds already, then every change.
        if s.scenario is not None:
            self._on_scenario("scenario", s.scenario)
        if s.constraints is not None:
            self._on_constraints("constraints", s.constraints)
        if s.plan is not None:
            self._on_plan("plan", s.plan)
        handlers: dict[str, Callable[[str, Any], None]] = {
            "scenario": self._on_scenario,
            "constraints": self._on_constraints,
            "plan": self._on_plan,
            "clock": self._on_clock,
            "ship": self._on_ship,
            "whales": self._on_whales,
            "replan": self._on_replan,
            "notice": self._on_notice,
        }
        for topic, handler in handlers.items():
            self._unsubscribe.append(s.subscribe(topic, handler))

    def close(self, complete: bool = True, reason: str | None = None) -> Path:
        """Stop listening, write the held last messages, the summary and index; the file's path.

        ``complete`` (the run reached its end, and nothing failed): the file is moved onto
        :attr:`path`. Otherwise it is finished with ``complete: false`` and ``reason`` in its
        summary and stays at :attr:`partial`, which is returned.
        """
        with self._lock:
            if self.closed:
                return self.path if self.path.exists() and not self.partial.exists() else self.partial
            self.closed = True
            for unsubscribe in self._unsubscribe:
                unsubscribe()
            if self._writer is None or self._stream is None:
                return self.path
            complete = complete and self.error is None
            if self.error is not None:
                reason = f"write error: {self.error}"
            try:
                if self.error is None:
                    for topic, (t_ns, message) in sorted(self._held.items(), key=lambda kv: kv[1][0]):
                        self._add(topic, t_ns, cdr_encoder(m.topic_spec(topic).ros_type)(message))
                    self._held.clear()
                    summary: dict[str, Any] = {"message_counts": self.message_counts, "complete": complete}
                    if not complete:
                        summary["stopped"] = reason or "the run did not reach its end"
                        summary["stopped_at_s"] = self._now_s()
                    self._writer.add_metadata("mute.summary", _as_metadata(summary))
                    self._writer.finish()
                self._stream.flush()
                os.fsync(self._stream.fileno())
            except OSError as exc:
                complete = False
                self._fail(exc)
            finally:
                with contextlib.suppress(OSError):
                    self._stream.close()
            if not complete:
                return self.partial
            try:
                os.replace(self.partial, self.path)
            except OSError as exc:
                raise MuteError(f"cannot move recording into place at {self.path}: {exc.strerror}") from None
        return self.path

    def _fail(self, exc: OSError) -> None:
        """Stop writing after an OS error (once) and tell :attr:`on_error`."""
        if self.error is not None:
            return
        self.error = f"{exc.strerror or type(exc).__name__} writing {self.partial}"
        log.debug("recording stopped: %s", self.error)
        if self.on_error is not None:
            self.on_error(self.error)

    # ------------------------------------------------------------ writing
    def _add(self, topic: str, t_ns: int, data: bytes) -> None:
        seq = self.message_counts[topic]
        self._writer.add_message(self._channels[topic], t_ns, data, t_ns, seq)
        self.message_counts[topic] = seq + 1
        assert self._stream is not None
        offset = self._stream.tell()
        now = time.monotonic()
        if now - self._last_flush >= self.flush_interval_s:
            self._writer.flush()  # finishes the chunk in progress and flushes the file
            self._last_flush = now
        elif offset != self._last_offset:  # a chunk was just finished: hand it to the OS
            self._stream.flush()
        self._last_offset = self._stream.tell()

    def write(self, topic: str, t_s: float, message: m.Message) -> None:
        """Serialise ``message`` (a dict in the layout of ``topic``'s ROS 2 type) and record it at ``t_s``."""
        spec = m.topic_spec(topic)
        t_ns = max(0, round(float(t_s) * 1e9))
        with self._lock:
            if self.closed or self._writer is None or self.error is not None:
                return
            k = self._offered[topic]
            self._offered[topic] = k + 1
            if k % self.every.get(topic, 1) == 0:
                self._held.pop(topic, None)
                try:
                    self._add(topic, t_ns, cdr_encoder(spec.ros_type)(message))
                except OSError as exc:
                    self._fail(exc)
            else:
                self._held[topic] = (t_ns, message)

    def _metadata(self, name: str, payload: Mapping[str, Any]) -> None:
        with self._lock:
            if not self.closed and self._writer is not None and self.error is None:
                try:
                    self._writer.add_metadata(name, _as_metadata(payload))
                except OSError as exc:
                    self._fail(exc)

    def _now_s(self) -> float:
        return float(self.state.clock)

    def _origin_xy(self) -> tuple[float, float]:
        if self._origin is None:
            scenario = self.state.scenario
            self._origin = m.enu_origin(scenario) if scenario is not None else (0.0, 0.0)
        return self._origin

    # ------------------------------------------------------------ state handlers
    def _on_scenario(self, _topic: str, scenario: Any) -> None:
        self._origin = m.enu_origin(scenario)
        payload: dict[str, Any] = {"name": scenario.name, "enu_origin_utm_m": list(self._origin)}
        if hasattr(scenario, "model_dump_json"):
            payload["scenario_json"] = scenario.model_dump_json()
        self._metadata("mute.scenario", payload)

    def _on_constraints(self, topic: str, constraints: Any) -> None:
        self.write("/planner/constraints", self._now_s(), m.constraints_message(constraints))

    def _on_plan(self, _topic: str, plan: Any) -> None:
        if plan is None:
            return
        t_s = self._now_s()
        voyage = m.route_voyage(plan)
        if voyage is not None:
            self.write("/planner/route", t_s, m.voyage_route_message(voyage, self._origin_xy(), t_s))
        summary = getattr(plan, "summary", None)
        if callable(summary):
            payload = {"t_s": t_s, "summary_json": json.dumps(summary(), default=_json_default)}
            self._metadata("mute.plan", payload)

    def _on_clock(self, _topic: str, t_s: float) -> None:
        self.write("/clock", t_s, m.clock_message(t_s))

    def _on_ship(self, _topic: str, ship: Any) -> None:
        for topic, msg in m.ship_messages(ship, self._origin_xy()).items():
            self.write(topic, ship.t_s, msg)

    def _on_whales(self, _topic: str, whales: Any) -> None:
        for topic, msg in m.whales_messages(whales, self._origin_xy()).items():
            self.write(topic, whales.t_s, msg)

    def _on_replan(self, _topic: str, status: Any) -> None:
        self.write("/planner/status", self._now_s(), m.replan_message(status))

    def _on_notice(self, _topic: str, notice: Any) -> None:
        if notice is not None:
            self.write("/twin/notice", self._now_s(), m.notice_message(notice))
