"""Read a twin recording (MCAP) into a :class:`~mute_console.sim.replay.Recording`.

:func:`load_recording` reads an MCAP file with the ``mcap`` stream reader and
the ``mcap-ros2-support`` CDR decoder only: nothing of the writer or of a
running twin is used. It rebuilds the ship track, the whale tracks, the
logged levels and the run metadata. A truncated or corrupt file (a killed
run's ``.partial``, a cut copy) gives what was recovered up to the damage,
with ``truncated`` set and ``problem`` saying what is wrong; a file with
nothing usable raises :class:`MuteError`.
"""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mute_console.errors import MuteError
from mute_console.sim import messages as m
from mute_console.sim.replay import Recording

MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The first bytes of every MCAP file."""

_LAZY_TOPICS = frozenset({"/whales/markers"})
"""Topics kept undecoded while reading: the markers only name the whales, needed when their count changes."""


@dataclass
class _Raw:
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    plans: list[dict[str, Any]] = field(default_factory=list)
    messages: dict[str, list[tuple[int, Any]]] = field(default_factory=dict)
    schemas: dict[str, str] = field(default_factory=dict)
    complete: bool = False
    problem: str | None = None
    decode_failures: int = 0
    lazy: dict[str, Any] = field(default_factory=dict)
    """Decoders of the topics kept as CDR bytes (:data:`_LAZY_TOPICS`)."""


def _read(path: Path) -> _Raw:
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory

    raw = _Raw()
    factory = DecoderFactory()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Any] = {}
    try:
        stream = open(path, "rb")  # noqa: SIM115 (closed below)
    except OSError as exc:
        raise MuteError(f"cannot read recording {path}: {exc.strerror or exc}") from exc
    with stream:
        if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise MuteError(f"{path} is not an MCAP recording (it does not start with the MCAP magic bytes)")
        stream.seek(0)
        try:
            for record in StreamReader(stream, validate_crcs=True, record_size_limit=256 * 2**20).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    schema = schemas.get(record.schema_id)
                    raw.schemas[record.topic] = schema.name if schema else ""
                    raw.messages.setdefault(record.topic, [])
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        raw.decode_failures += 1
                        continue
                    decoder = decoders.get(channel.id)
                    if decoder is None:
                        decoder = factory.decoder_for(
                            channel.message_encoding, schemas.get(channel.schema_id)
                        )
                        if decoder is None:
                            continue  # not a ROS 2 channel: ignore
                        decoders[channel.id] = decoder
                    if channel.topic in _LAZY_TOPICS:  # decoded only where needed (see load_recording)
                        raw.lazy[channel.topic] = decoder
                        raw.messages[channel.topic].append((record.log_time, record.data))
                        continue
                    try:
                        raw.messages[channel.topic].append((record.log_time, decoder(record.data)))
                    except Exception:
                        raw.decode_failures += 1
                elif isinstance(record, Metadata):
                    if record.name == "mute.plan":
                        try:
                            t_s = float(json.loads(record.metadata.get("t_s", "0")))
                            summary = json.loads(record.metadata.get("summary_json", "{}"))
                            if not isinstance(summary, dict) or not math.isfinite(t_s):
                                raise ValueError("not a plan summary")
                            raw.plans.append({"t_s": t_s, "summary": summary})
                        except (TypeError, ValueError):
                            raw.decode_failures += 1
                    raw.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    raw.complete = True
        except EndOfFile:
            raw.problem = (
                f"the file ends at byte {stream.tell()} without an MCAP footer "
                "(the run was killed before closing it, or the file was cut)"
            )
        except Exception as exc:
            raw.problem = (
                f"the file is cut or damaged near byte {stream.tell()} ({type(exc).__name__}: {exc})"
            )
    summary = raw.metadata.get("mute.summary", {})
    if raw.complete and summary.get("complete") == "false":
        raw.complete = False
        try:
            at = f" at t = {float(summary.get('stopped_at_s', 'nan')) / 3600:.2f} h"
        except ValueError:
            at = ""
        stopped = summary.get("stopped", '"the run did not reach its end"')
        with contextlib.suppress(ValueError):
            stopped = str(json.loads(stopped))
        _note(raw, f"the run was stopped before its end{at}: {stopped}")
    if raw.decode_failures and raw.problem is None:
        raw.problem = f"{raw.decode_failures} message(s) could not be decoded and were skipped"
    return raw


def _origin(raw: _Raw) -> tuple[float, float] | None:
    for name in ("mute.scenario", "mute"):
        text = raw.metadata.get(name, {}).get("enu_origin_utm_m")
        if text:
            try:
                x, y = (float(v) for v in json.loads(text))
            except (TypeError, ValueError):
                _note(raw, f"metadata {name}.enu_origin_utm_m is not two numbers; ignored")
                continue
            if math.isfinite(x) and math.isfinite(y):
                return x, y
            _note(raw, f"metadata {name}.enu_origin_utm_m is not finite; ignored")
    return None


def _note(raw: _Raw, problem: str) -> None:
    raw.problem = problem if raw.problem is None else f"{raw.problem}; {problem}"


def _drop_foreign_topics(raw: _Raw) -> None:
    """Drop the messages of twin topics recorded with another message type than the twin's."""
    for spec in m.OUTPUT_TOPICS:
        name = raw.schemas.get(spec.name)
        if name is not None and name != spec.ros_type and raw.messages.get(spec.name):
            raw.messages[spec.name] = []
            _note(raw, f"topic {spec.name} holds {name or 'untyped'} messages, not {spec.ros_type}; ignored")


def _origin_from_fix_and_pose(raw: _Raw) -> tuple[float, float]:
    """Recover the ENU origin from a ship fix and the pose logged at the same time."""
    from mute_console.data.geo import latlon_to_utm

    poses = dict(raw.messages.get("/ship/pose", []))
    for t_ns, fix in raw.messages.get("/ship/fix", []):
        pose = poses.get(t_ns)
        if pose is not None:
            x, y = latlon_to_utm(fix.latitude, fix.longitude)
            return float(x) - pose.pose.position.x, float(y) - pose.pose.position.y
    return 0.0, 0.0


def _by_time(raw: _Raw, topic: str) -> dict[int, Any]:
    return dict(raw.messages.get(topic, []))


def _whale_ids(markers: Any) -> list[str]:
    spheres = [mk for mk in markers.markers if mk.ns == m.WHALE_MARKER_NS]
    return [mk.text for mk in sorted(spheres, key=lambda mk: mk.id)]


def load_recording(path: str | Path) -> Recording:
    """Read a recording; see the module doc. Raises MuteError when nothing usable is in it."""

    p = Path(path)
    if not p.is_file():
        raise MuteError(f"no recording at {p}")
    raw = _read(p)
    _drop_foreign_topics(raw)
    try:
        return _build(p, raw)
    except (AttributeError, TypeError, ValueError, KeyError, IndexError) as exc:
        raise MuteError(
            f"{p}: not a readable twin recording (its messages or metadata do not fit: "
            f"{type(exc).__name__}: {exc})"
        ) from None


def _build(p: Path, raw: _Raw) -> Recording:
    from mute_console.data.geo import latlon_to_utm

    counts = {topic: len(msgs) for topic, msgs in raw.messages.items()}
    fixes = raw.messages.get("/ship/fix", [])
    poses = raw.messages.get("/whales/poses", [])
    if not fixes and not poses:
        what = raw.problem or "it holds no /ship/fix or /whales/poses message"
        recovered = f"recovered {sum(counts.values())} message(s) on {len(counts)} topic(s)"
        raise MuteError(f"nothing to replay in {p}: {what}; {recovered}")
    origin = _origin(raw) or _origin_from_fix_and_pose(raw)

    # Ship track.
    speed = _by_time(raw, "/ship/speed_kn")
    heading = _by_time(raw, "/ship/heading_deg")
    source = _by_time(raw, "/ship/source_level")
    ship_t = np.array([m.stamp_to_s(f.header.stamp) for _, f in fixes], dtype=float)
    lat = np.array([f.latitude for _, f in fixes], dtype=float)
    lon = np.array([f.longitude for _, f in fixes], dtype=float)
    bad = ~(np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & (np.abs(lon) <= 180))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise MuteError(
            f"{p}: {int(bad.sum())} ship fix(es) have no valid position (first at t = {ship_t[k]:.1f} s: "
            f"lat {lat[k]}, lon {lon[k]})"
        )
    sx, sy = latlon_to_utm(lat, lon) if lat.size else (np.zeros(0), np.zeros(0))
    n_band = max((len(v.data) for v in source.values()), default=0)
    band = np.full((len(fixes), n_band), np.nan)
    for i, (t_ns, _) in enumerate(fixes):
        msg = source.get(t_ns)
        if msg is not None and len(msg.data) == n_band:
            band[i] = np.asarray(msg.data, dtype=float)

    def scalar(table: dict[int, Any], t_ns: int) -> float:
        msg = table.get(t_ns)
        return float(msg.data) if msg is not None else math.nan

    # Whale tracks: ids from the markers, in order of first appearance.
    markers = _by_time(raw, "/whales/markers")
    received = _by_time(raw, "/whales/received_level")
    band_rx = _by_time(raw, "/whales/received_band_level")
    cumulative = _by_time(raw, "/whales/cumulative_sel")
    ids: list[str] = []
    sample_ids: list[list[str]] = []
    last_ids: list[str] = []
    marker_decoder = raw.lazy.get("/whales/markers")
    for t_ns, pose_array in poses:
        n = len(pose_array.poses)
        data = markers.get(t_ns)
        if data is not None and marker_decoder is not None and (len(last_ids) != n or not ids):
            try:
                last_ids = _whale_ids(marker_decoder(data))
            except Exception:
                raw.decode_failures += 1
        these = last_ids if len(last_ids) == n else [f"W{i + 1}" for i in range(n)]
        sample_ids.append(these)
        ids.extend(w for w in these if w not in ids)
    n_w, n_t = len(ids), len(poses)
    col = {w: k for k, w in enumerate(ids)}
    wxy = np.full((n_w, n_t, 2), np.nan)
    wz = np.full((n_w, n_t), np.nan)
    rx = np.full((n_w, n_t), np.nan)
    csel = np.full((n_w, n_t), np.nan)
    rx_band_bands = max((int(m.multi_array_values(v).shape[-1]) for v in band_rx.values()), default=n_band)
    rx_band = np.full((n_w, n_t, rx_band_bands), np.nan)
    times = np.zeros(n_t)
    for j, (t_ns, pose_array) in enumerate(poses):
        times[j] = m.stamp_to_s(pose_array.header.stamp)
        rows = [col[w] for w in sample_ids[j]]
        for r, pose in zip(rows, pose_array.poses, strict=True):
            wxy[r, j] = (pose.position.x + origin[0], pose.position.y + origin[1])
            wz[r, j] = -pose.position.z
        for table, target in ((received, rx), (cumulative, csel)):
            msg = table.get(t_ns)
            if msg is not None and len(msg.data) == len(rows):
                target[rows, j] = np.asarray(msg.data, dtype=float)
        msg = band_rx.get(t_ns)
        if msg is not None:
            values = m.multi_array_values(msg)
            if values.ndim == 2 and values.shape == (len(rows), rx_band_bands):
                rx_band[rows, j] = values

    # A cut file can end inside a snapshot: keep whale samples up to the last one whose SEL was logged.
    logged = np.flatnonzero(~np.isnan(csel).all(axis=0)) if n_w else np.zeros(0, int)
    keep = int(logged[-1]) + 1 if logged.size else 0
    if keep < n_t and not raw.complete:
        times, wxy, wz, rx, csel, rx_band = (
            a[:keep] if a is times else a[:, :keep] for a in (times, wxy, wz, rx, csel, rx_band)
        )

    routes = []
    for _, path_msg in raw.messages.get("/planner/route", []):
        rt = np.array([m.stamp_to_s(ps.header.stamp) for ps in path_msg.poses], dtype=float)
        rxy = np.array([(ps.pose.position.x, ps.pose.position.y) for ps in path_msg.poses], dtype=float)
        routes.append((m.stamp_to_s(path_msg.header.stamp), rt, rxy.reshape(-1, 2) + np.asarray(origin)))

    return Recording(
        path=p,
        metadata=raw.metadata,
        plan_summaries=raw.plans,
        message_counts=counts,
        schemas=raw.schemas,
        complete=raw.complete,
        truncated=not raw.complete or raw.problem is not None,
        problem=raw.problem,
        ship_times_s=ship_t,
        ship_xy_m=np.column_stack([sx, sy]).reshape(-1, 2),
        ship_lat=lat,
        ship_lon=lon,
        ship_heading_deg=np.array([scalar(heading, t) for t, _ in fixes], dtype=float),
        ship_speed_kn=np.array([scalar(speed, t) for t, _ in fixes], dtype=float),
        ship_source_band_db=band,
        whale_ids=tuple(ids),
        times_s=times,
        whale_xy_m=wxy,
        whale_depth_m=wz,
        received_db=rx,
        received_band_db=rx_band,
        cumulative_sel_db=csel,
        routes=routes,
        enu_origin_utm_m=origin,
    )
