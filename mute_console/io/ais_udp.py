"""Live AIS over UDP: NMEA 0183 ``!AIVDM``/``!AIVDO`` sentences from a bridge system or an AIS receiver.

Bridge systems, AIS transponders and shore receivers send their sentences as
UDP datagrams (one or several lines each, often to port 10110). This module
receives and decodes them and sends a file of them, for tests and demos.

* :class:`AisDecoder` turns lines into
  :class:`~mute_console.sim.state.VesselReport` objects with ``pyais``: an
  optional NMEA 4.10 tag block (``\\s:rx,c:1721052000*hh\\``) is accepted and
  ignored (a live feed is "now"); multi-sentence messages are reassembled per
  sentence type (VDM/VDO), channel and sequence id, within
  :data:`FRAGMENT_TIMEOUT_S`; bad checksums, malformed or non-AIS lines,
  incomplete multi-part messages and undecodable payloads are skipped and
  counted (:attr:`AisDecoder.counts`). Position reports (types 1, 2, 3, 18, 19,
  27) give position, speed and course; static messages (5, 19, 24) the name,
  ship type and length (bow + stern). ``!AIVDO`` is the own ship.
* :class:`AisUdpReceiver` binds a UDP socket (checked at construction: a bad
  host or a port in use is a one-line :class:`~mute_console.errors.MuteError`)
  and decodes every datagram in a background thread, handing each report to a
  callable.
* :func:`twin_feed` is that callable for a twin: own-ship position reports
  (``!AIVDO``, or the ``own_mmsi``) become ship fixes, as ``/ship/external_fix``
  does; every other vessel's reports go to the traffic agent.
* :func:`send_nmea` replays an NMEA file to a UDP port in real time scaled by
  ``speed`` (the tag blocks' ``c:`` receiver times set the pace).

Domain packages never import this module: the CLI and the console wire it to
the twin's :class:`~mute_console.sim.state.TwinState`.
"""

from __future__ import annotations

import math
import re
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mute_console.errors import MuteError
from mute_console.sim.state import ShipFix, TwinState, VesselReport

DEFAULT_PORT = 10110
"""The usual NMEA-over-IP port."""
FRAGMENT_TIMEOUT_S = 10.0
"""A multi-part message whose next fragment has not come within this many wall s is dropped."""
MAX_DATAGRAM = 65_535
POSITION_TYPES: frozenset[int] = frozenset({1, 2, 3, 18, 19, 27})
STATIC_TYPES: frozenset[int] = frozenset({5, 19, 24})
_TAG_TIME = re.compile(r"(?:^|,)c:(\d+(?:\.\d+)?)")
_LINE_START = re.compile(r"[!\\]")

Report = Callable[[VesselReport], None]


def _float(
    value: Any, not_available: float | None = None, lo: float = -math.inf, hi: float = math.inf
) -> float | None:
    """A decoded field as float; None when missing, not finite, out of range or the "not available" code."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    if not math.isfinite(v) or (not_available is not None and abs(v - not_available) < 1e-6):
        return None
    return v if lo <= v <= hi else None


def report_from_message(msg: Any, own: bool) -> VesselReport | None:
    """A :class:`VesselReport` from a decoded ``pyais`` message; None for message types we do not use."""
    kind = int(msg.msg_type)
    mmsi = int(getattr(msg, "mmsi", 0) or 0)
    if kind not in POSITION_TYPES and kind not in STATIC_TYPES:
        return None
    fields: dict[str, Any] = {}
    if kind in POSITION_TYPES:
        lat = _float(getattr(msg, "lat", None), 91.0, -90.0, 90.0)
        lon = _float(getattr(msg, "lon", None), 181.0, -180.0, 180.0)
        if lat is not None and lon is not None and not (lat == 0.0 and lon == 0.0):
            fields.update(lat=lat, lon=lon)
        fields["sog_kn"] = _float(getattr(msg, "speed", None), 102.3, 0.0, 102.2)
        fields["cog_deg"] = _float(getattr(msg, "course", None), 360.0, 0.0, 359.99)
        fields["heading_deg"] = _float(getattr(msg, "heading", None), 511.0, 0.0, 359.0)
    if kind in STATIC_TYPES:
        name = str(getattr(msg, "shipname", "") or "").strip(" @")
        if name:
            fields["name"] = name
        ship_type = _float(getattr(msg, "ship_type", None), 0.0, 1.0, 99.0)
        if ship_type is not None:
            fields["ais_type"] = int(ship_type)
        bow, stern = _float(getattr(msg, "to_bow", None)), _float(getattr(msg, "to_stern", None))
        if bow and stern and bow > 0 and stern > 0:
            fields["length_m"] = bow + stern
    return VesselReport(mmsi=mmsi, msg_type=kind, own=own, **fields)


@dataclass
class _Pending:
    parts: list[Any]
    started: float


class AisDecoder:
    """NMEA 0183 AIS lines to vessel reports (see the module doc); not thread-safe."""

    def __init__(
        self, fragment_timeout_s: float = FRAGMENT_TIMEOUT_S, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.fragment_timeout_s = float(fragment_timeout_s)
        self.clock = clock
        self.counts: Counter[str] = Counter()
        """Lines, sentences, messages, reports and every skip reason, by name."""
        self._pending: dict[tuple[str, str, str, int], _Pending] = {}

    def feed(self, data: bytes | str) -> list[VesselReport]:
        """Decode one datagram (one or several lines); the reports it completes, in order."""
        text = data.decode("ascii", errors="replace") if isinstance(data, bytes) else data
        out: list[VesselReport] = []
        for raw in text.splitlines():
            line = raw.strip()
            if not line:
                continue
            self.counts["lines"] += 1
            out += self._line(line)
        self._expire()
        return out

    def _line(self, line: str) -> list[VesselReport]:
        from pyais.decode import decode_nmea_line
        from pyais.exceptions import AISBaseException, UnknownMessageException
        from pyais.messages import AISSentence

        m = _LINE_START.search(line)
        if m is None:
            self.counts["not an AIS sentence"] += 1
            return []
        body = line[m.start() :]
        try:
            sentence = decode_nmea_line(body.encode("ascii", errors="replace"))
        except UnknownMessageException:
            self.counts["not an AIS sentence"] += 1
            return []
        except (AISBaseException, ValueError, IndexError, TypeError):
            self.counts["malformed sentence"] += 1
            return []
        if not isinstance(sentence, AISSentence):
            self.counts["not an AIS sentence"] += 1
            return []
        self.counts["sentences"] += 1
        if not sentence.is_valid:
            self.counts["bad checksum"] += 1
            return []
        own = str(sentence.type).upper() == "VDO"
        if sentence.frag_cnt == 1:
            return self._decode([sentence], own)
        key = (str(sentence.type), str(sentence.channel), str(sentence.seq_id), int(sentence.frag_cnt))
        pending = self._pending.get(key)
        if sentence.frag_num == 1:
            if pending is not None:
                self.counts["incomplete multi-part message"] += 1
            self._pending[key] = _Pending([sentence], self.clock())
            return []
        if pending is None or pending.parts[-1].frag_num != sentence.frag_num - 1:
            self.counts["incomplete multi-part message"] += 1
            self._pending.pop(key, None)
            return []
        pending.parts.append(sentence)
        if sentence.frag_num < sentence.frag_cnt:
            return []
        del self._pending[key]
        return self._decode(pending.parts, own)

    def _decode(self, parts: list[Any], own: bool) -> list[VesselReport]:
        from pyais.exceptions import AISBaseException
        from pyais.messages import AISSentence

        try:
            sentence = parts[0] if len(parts) == 1 else AISSentence.assemble_from_iterable(parts)
            msg = sentence.decode()
        except (AISBaseException, ValueError, IndexError, KeyError, TypeError):
            self.counts["undecodable message"] += 1
            return []
        self.counts["messages"] += 1
        self.counts[f"type {int(msg.msg_type)}"] += 1
        report = report_from_message(msg, own)
        if report is None:
            self.counts["other message types"] += 1
            return []
        if int(msg.msg_type) in POSITION_TYPES and not report.has_position:
            self.counts["position not available"] += 1
        self.counts["reports"] += 1
        return [report]

    def _expire(self) -> None:
        now = self.clock()
        for key in [k for k, p in self._pending.items() if now - p.started > self.fragment_timeout_s]:
            del self._pending[key]
            self.counts["incomplete multi-part message"] += 1

    def summary(self) -> dict[str, int]:
        """The counts as a plain dict (for ``--json``)."""
        return dict(sorted(self.counts.items()))


def _resolve(host: str, port: int, what: str) -> tuple[int, tuple[Any, ...]]:
    if not 1 <= int(port) <= 65535:
        raise MuteError(f"{what} {port}: a UDP port must be 1-65535")
    try:
        infos = socket.getaddrinfo(host, int(port), type=socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise MuteError(f"{what}: cannot resolve host {host!r} ({reason})") from None
    family, _type, _proto, _name, address = infos[0]
    return family, address


class AisUdpReceiver:
    """A UDP socket on ``host``:``port`` decoding AIS into ``on_report`` in a background thread.

    Binding happens here, so a bad host or a port in use fails at once with a
    :class:`~mute_console.errors.MuteError` naming ``option`` (the CLI flag).
    :meth:`start` starts the thread, :meth:`close` stops it (within 0.2 s).
    ``on_report`` runs in the receiver thread; an exception there is counted
    (``"report handler failed"``) and does not stop the feed.
    """

    def __init__(
        self, port: int, on_report: Report, *, host: str = "127.0.0.1", option: str = "--ais-udp"
    ) -> None:
        import pyais.decode  # noqa: F401  (1-2 s to import: not in the middle of a feed)

        family, address = _resolve(host, port, option)
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self.sock.bind(address)
        except OSError as exc:
            self.sock.close()
            reason = "port in use" if exc.errno in (98, 48) else (exc.strerror or str(exc))
            raise MuteError(f"{option} {port}: cannot listen on udp://{host}:{port} ({reason})") from None
        self.sock.settimeout(0.2)
        self.host, self.port = host, int(self.sock.getsockname()[1])
        self.on_report = on_report
        self.decoder = AisDecoder()
        self.datagrams = 0
        self.last_datagram_s: float | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mute-ais-udp", daemon=True)

    @property
    def url(self) -> str:
        return f"udp://{self.host}:{self.port}"

    def start(self) -> AisUdpReceiver:
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, _addr = self.sock.recvfrom(MAX_DATAGRAM)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            with self._lock:
                self.datagrams += 1
                self.last_datagram_s = time.monotonic()
                reports = self.decoder.feed(data)
            for report in reports:
                try:
                    self.on_report(report)
                except Exception:  # a bad report must not stop the feed
                    with self._lock:
                        self.decoder.counts["report handler failed"] += 1

    def summary(self) -> dict[str, Any]:
        """Where it listens, datagrams received and the decoder's counts."""
        with self._lock:
            return {"listen": self.url, "datagrams": self.datagrams, **self.decoder.summary()}

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        self.sock.close()

    def __enter__(self) -> AisUdpReceiver:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


@dataclass
class FeedCounts:
    """What :func:`twin_feed` did with the reports (own-ship fixes, other vessels' reports)."""

    own_fixes: int = 0
    own_other: int = 0
    """Own-ship reports without a position (static data, "not available")."""
    traffic_reports: int = 0
    own_mmsi: int | None = None
    last_own_fix: tuple[float, float] | None = None
    vessels: set[int] | None = None

    def summary(self) -> dict[str, Any]:
        return {
            "own_mmsi": self.own_mmsi,
            "own_fixes": self.own_fixes,
            "own_reports_without_position": self.own_other,
            "traffic_reports": self.traffic_reports,
            "traffic_vessels": len(self.vessels or ()),
            "last_own_fix": list(self.last_own_fix) if self.last_own_fix else None,
        }


def twin_feed(state: TwinState, own_mmsi: int | None = None) -> tuple[Report, FeedCounts]:
    """A report handler for ``state`` and its counts: own ship (``!AIVDO`` or ``own_mmsi``) to ship fixes
    (course over ground, else heading; speed over ground), everything else to the traffic agent."""
    counts = FeedCounts(own_mmsi=own_mmsi, vessels=set())
    lock = threading.Lock()

    def handle(report: VesselReport) -> None:
        own = report.own or (own_mmsi is not None and report.mmsi == own_mmsi)
        with lock:
            if own:
                if not report.has_position:
                    counts.own_other += 1
                    return
                counts.own_fixes += 1
                counts.last_own_fix = (float(report.lat), float(report.lon))  # type: ignore[arg-type]
            else:
                counts.traffic_reports += 1
                assert counts.vessels is not None
                counts.vessels.add(report.mmsi)
        if own:
            heading = report.cog_deg if report.cog_deg is not None else report.heading_deg
            state.submit_ship_fix(
                ShipFix(lat=report.lat, lon=report.lon, heading_deg=heading, speed_kn=report.sog_kn)  # type: ignore[arg-type]
            )
        else:
            state.submit_vessel_report(report)

    return handle, counts


# ------------------------------------------------------------------------------ sending
def nmea_lines(path: str | Path) -> list[tuple[float | None, str]]:
    """(tag block ``c:`` receiver time in unix s or None, line) of every AIS line of an NMEA file.

    ``#`` comments and blank lines are left out; a file without any ``!..VDM``/``!..VDO``
    sentence is a :class:`~mute_console.errors.MuteError`.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii", errors="replace")
    except OSError as exc:
        raise MuteError(f"--file {p}: cannot read it ({exc.strerror or exc})") from None
    out: list[tuple[float | None, str]] = []
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#") or not re.search(r"![A-Za-z]{2}VD[MO],", line):
            continue
        t: float | None = None
        if line.startswith("\\"):
            tag = line[1 : line.find("\\", 1)] if line.find("\\", 1) > 0 else ""
            hit = _TAG_TIME.search(tag.split("*")[0])
            if hit:
                t = float(hit.group(1))
                t = t / 1000.0 if t > 1e11 else t
        out.append((t, line))
    if not out:
        raise MuteError(f"--file {p}: no AIVDM/AIVDO sentences in it (not an NMEA AIS file?)")
    return out


def send_nmea(
    lines: Iterable[tuple[float | None, str]],
    port: int,
    *,
    host: str = "127.0.0.1",
    speed: float = 60.0,
    sleep: Callable[[float], None] = time.sleep,
    stop: threading.Event | None = None,
    option: str = "--port",
) -> dict[str, Any]:
    """Send each line as one UDP datagram to ``host``:``port``, paced by its time at ``speed`` x real time.

    A line's delay from the first timed line is (its time - the first time) / ``speed`` (wall s);
    untimed lines (a multi-part message's later fragments) go straight after the previous line,
    and times that go backwards (a duplicate heard late) are sent at once. Returns counts and
    the wall and feed time covered (s).
    """
    if not speed > 0 or not math.isfinite(speed):
        raise MuteError(f"--speed must be a finite number > 0, got {speed!r}")
    family, address = _resolve(host, port, option)
    sent = 0
    first: float | None = None
    last_t: float | None = None
    t0 = time.monotonic()
    with socket.socket(family, socket.SOCK_DGRAM) as sock:
        for t, line in lines:
            if stop is not None and stop.is_set():
                break
            if t is not None:
                first = t if first is None else first
                due = (t - first) / speed - (time.monotonic() - t0)
                if due > 0:
                    sleep(due)
                last_t = t if last_t is None else max(last_t, t)
            try:
                sock.sendto((line + "\r\n").encode("ascii", errors="replace"), address)
            except OSError as exc:
                where = f"udp://{host}:{port}"
                raise MuteError(f"{option} {port}: cannot send to {where} ({exc.strerror})") from None
            sent += 1
    return {
        "sent": sent,
        "to": f"udp://{host}:{port}",
        "speed": speed,
        "feed_s": (last_t - first) if first is not None and last_t is not None else 0.0,
        "wall_s": time.monotonic() - t0,
    }
