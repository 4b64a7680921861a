"""The twin's ROS 2 topic table and the state-snapshot -> message-dict conversions.

One table (:data:`TOPIC_TABLE`) names every topic the twin publishes or
listens to, with its ROS 2 type, frame id, units and the state topic it comes
from. The functions below turn :mod:`mute_console.sim.state` snapshots into
plain ``dict`` messages laid out exactly like the ROS 2 types (nested dicts,
lists of floats), e.g. ``{"header": {"stamp": {"sec": 12, "nanosec": 0},
"frame_id": "ship"}, "latitude": ...}``. The MCAP recorder serialises these
dicts to CDR and the ROS 2 bridge fills rclpy messages from them, so a
recording and the live topics carry the same data. Pure functions, no rclpy.

Conventions:

* stamps are simulation time, s from departure (``/clock`` carries the same);
* frame ``enu`` is the local east-north-up frame in metres anchored at the
  scenario's departure point: the UTM 10N grid offset from that point (x east,
  y grid north, z up; the grid convergence there is under 0.1 deg), so
  ``x_enu = x_utm - x0``. Whales sit at ``z = -depth``;
* orientations come from the heading (deg clockwise from north): yaw =
  90 deg - heading, counter-clockwise from east;
* ``Float64MultiArray`` layouts label their axes ``whale`` and ``band_hz``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, is_dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.sim.state import (
    Constraints,
    Notice,
    ReplanStatus,
    ShipFix,
    ShipState,
    WhaleDetection,
    WhalesState,
)

Message = dict[str, Any]

FRAME_ENU = "enu"
FRAME_SHIP = "ship"
NAVSAT_STATUS_FIX = 0
NAVSAT_SERVICE_GPS = 1
MARKER_SPHERE = 2
MARKER_TEXT = 9
MARKER_ADD = 0
MARKER_DELETEALL = 3
WHALE_MARKER_NS = "whales"
WHALE_LABEL_NS = "whale_labels"
WHALE_MARKER_DIAMETER_M = 400.0
"""Sphere size of a whale marker (m): visible at the scale of the Salish Sea."""


@dataclass(frozen=True)
class TopicSpec:
    """One ROS 2 topic of the twin."""

    name: str
    ros_type: str
    """Full ROS 2 type name, ``pkg/msg/Type``."""
    frame_id: str
    """``header.frame_id`` of its messages ("" when the type has no header)."""
    direction: Literal["out", "in"]
    """``out``: the twin publishes (and records) it; ``in``: the twin listens (a real system's input)."""
    source: str
    """The :class:`~mute_console.sim.state.TwinState` topic it comes from (``out``) or goes to (``in``)."""
    description: str
    units: str


TOPIC_TABLE: tuple[TopicSpec, ...] = (
    TopicSpec("/clock", "rosgraph_msgs/msg/Clock", "", "out", "clock",
              "simulation time; the ROS nodes run on it (use_sim_time)", "s from departure"),
    TopicSpec("/ship/fix", "sensor_msgs/msg/NavSatFix", FRAME_SHIP, "out", "ship",
              "ship position (WGS84)", "deg"),
    TopicSpec("/ship/pose", "geometry_msgs/msg/PoseStamped", FRAME_ENU, "out", "ship",
              "ship position in the local ENU frame, orientation from the heading", "m"),
    TopicSpec("/ship/speed_kn", "std_msgs/msg/Float64", "", "out", "ship",
              "speed over ground", "kn"),
    TopicSpec("/ship/heading_deg", "std_msgs/msg/Float64", "", "out", "ship",
              "course over ground, clockwise from north", "deg"),
    TopicSpec("/ship/source_level", "std_msgs/msg/Float64MultiArray", "", "out", "ship",
              "JOMOPANS-ECHO band source levels (dim band_hz)", "dB re 1 uPa m"),
    TopicSpec("/planner/route", "nav_msgs/msg/Path", FRAME_ENU, "out", "plan",
              "planned route; each pose's stamp is its planned time, the last one the ETA", "m, s"),
    TopicSpec("/planner/status", "std_msgs/msg/String", "", "out", "replan",
              "replan status as JSON {state, progress, message, reason}", "-"),
    TopicSpec("/planner/constraints", "std_msgs/msg/String", "", "out", "constraints",
              "voyage constraints as JSON {eta_h, speed_min_kn, speed_max_kn}", "h, kn"),
    TopicSpec("/twin/notice", "std_msgs/msg/String", "", "out", "notice",
              "operator notices as JSON {level, message}", "-"),
    TopicSpec("/whales/poses", "geometry_msgs/msg/PoseArray", FRAME_ENU, "out", "whales",
              "whale positions in ENU, z = -depth, in whale order", "m"),
    TopicSpec("/whales/markers", "visualization_msgs/msg/MarkerArray", FRAME_ENU, "out", "whales",
              "labelled whale markers (spheres ns 'whales' with text = whale id, plus text labels)", "m"),
    TopicSpec("/whales/received_level", "std_msgs/msg/Float64MultiArray", "", "out", "whales",
              "broadband received level per whale (dim whale)", "dB re 1 uPa"),
    TopicSpec("/whales/received_band_level", "std_msgs/msg/Float64MultiArray", "", "out", "whales",
              "received band levels, whale x band (dims whale, band_hz)", "dB re 1 uPa"),
    TopicSpec("/whales/cumulative_sel", "std_msgs/msg/Float64MultiArray", "", "out", "whales",
              "SEL accumulated since departure per whale (dim whale)", "dB re 1 uPa^2 h"),
    TopicSpec("/ship/external_fix", "sensor_msgs/msg/NavSatFix", FRAME_SHIP, "in", "ship",
              "a real bridge system's GNSS fix; drives the ship agent", "deg"),
    TopicSpec("/whales/detections", "sensor_msgs/msg/NavSatFix", "", "in", "whales",
              "one detected whale per message (passive acoustic monitoring): header.frame_id = whale id, "
              "altitude = -depth", "deg, m"),
)  # fmt: skip
"""Every topic of the twin, outputs first."""

OUTPUT_TOPICS: tuple[TopicSpec, ...] = tuple(t for t in TOPIC_TABLE if t.direction == "out")
INPUT_TOPICS: tuple[TopicSpec, ...] = tuple(t for t in TOPIC_TABLE if t.direction == "in")


def topic_spec(name: str) -> TopicSpec:
    """The table entry of topic ``name``."""
    for spec in TOPIC_TABLE:
        if spec.name == name:
            return spec
    raise KeyError(f"unknown topic {name!r}")


def topics_from(state_topic: str) -> tuple[TopicSpec, ...]:
    """The output topics fed by one state topic (``ship`` -> the five ``/ship/*`` topics)."""
    return tuple(t for t in OUTPUT_TOPICS if t.source == state_topic)


# ---------------------------------------------------------------- building blocks
def stamp(t_s: float) -> Message:
    """``builtin_interfaces/Time`` of a simulation time (s from departure; negative clamps to 0)."""
    ns = max(0, round(float(t_s) * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def stamp_to_s(value: Any) -> float:
    """Seconds of a ``builtin_interfaces/Time`` given as a dict or an object with ``sec``/``nanosec``."""
    sec = value["sec"] if isinstance(value, dict) else value.sec
    nanosec = value["nanosec"] if isinstance(value, dict) else value.nanosec
    return float(sec) + float(nanosec) * 1e-9


def header(t_s: float, frame_id: str) -> Message:
    """``std_msgs/Header`` at simulation time ``t_s`` (s)."""
    return {"stamp": stamp(t_s), "frame_id": frame_id}


def quaternion_from_heading(heading_deg: float) -> Message:
    """Orientation (about z) of a heading clockwise from north (deg): yaw = 90 - heading."""
    yaw = math.radians(90.0 - float(heading_deg))
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2.0), "w": math.cos(yaw / 2.0)}


def heading_from_quaternion(q: Any) -> float:
    """Heading clockwise from north (deg, 0-360) of a yaw-only orientation (dict or object)."""
    z = q["z"] if isinstance(q, dict) else q.z
    w = q["w"] if isinstance(q, dict) else q.w
    yaw = 2.0 * math.atan2(z, w)
    return (90.0 - math.degrees(yaw)) % 360.0


def enu_origin(scenario: Any) -> tuple[float, float]:
    """UTM 10N (m) of the scenario's departure point: the origin of frame ``enu``."""
    from mute_console.data.geo import latlon_to_utm

    dep = scenario.voyage.departure
    x, y = latlon_to_utm(dep.lat, dep.lon)
    return float(x), float(y)


def to_enu(xy_m: ArrayLike, origin: tuple[float, float]) -> NDArray[np.float64]:
    """UTM 10N (m) -> frame ``enu`` (m); ``xy_m`` has a trailing axis of 2."""
    return np.asarray(xy_m, dtype=float) - np.asarray(origin, dtype=float)


def from_enu(xy_enu: ArrayLike, origin: tuple[float, float]) -> NDArray[np.float64]:
    """Frame ``enu`` (m) -> UTM 10N (m)."""
    return np.asarray(xy_enu, dtype=float) + np.asarray(origin, dtype=float)


def _floats(values: ArrayLike) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


def multi_array(values: ArrayLike, labels: Sequence[str]) -> Message:
    """``std_msgs/Float64MultiArray`` of a row-major array whose axes are named ``labels``."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim != len(labels):
        raise ValueError(f"{arr.ndim}-D array needs {arr.ndim} labels, got {list(labels)}")
    strides = [int(np.prod(arr.shape[i:])) for i in range(arr.ndim)]
    dims = [
        {"label": label, "size": int(size), "stride": stride}
        for label, size, stride in zip(labels, arr.shape, strides, strict=True)
    ]
    return {"layout": {"dim": dims, "data_offset": 0}, "data": _floats(arr)}


def multi_array_values(msg: Any) -> NDArray[np.float64]:
    """The array of a ``Float64MultiArray`` (dict or object), reshaped by its layout dims."""
    layout = msg["layout"] if isinstance(msg, dict) else msg.layout
    dims = layout["dim"] if isinstance(layout, dict) else layout.dim
    data = msg["data"] if isinstance(msg, dict) else msg.data
    shape = tuple(int(d["size"] if isinstance(d, dict) else d.size) for d in dims)
    arr = np.asarray(data, dtype=float)
    return arr.reshape(shape) if shape and int(np.prod(shape)) == arr.size else arr


def _navsatfix(t_s: float, frame_id: str, lat: float, lon: float, altitude_m: float = 0.0) -> Message:
    return {
        "header": header(t_s, frame_id),
        "status": {"status": NAVSAT_STATUS_FIX, "service": NAVSAT_SERVICE_GPS},
        "latitude": float(lat),
        "longitude": float(lon),
        "altitude": float(altitude_m),
        "position_covariance": [0.0] * 9,
        "position_covariance_type": 0,
    }


def _pose(x: float, y: float, z: float, orientation: Message | None = None) -> Message:
    return {
        "position": {"x": float(x), "y": float(y), "z": float(z)},
        "orientation": orientation or {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    }


def _json_string(obj: Any) -> Message:
    data = asdict(obj) if is_dataclass(obj) and not isinstance(obj, type) else obj
    return {"data": json.dumps(data, sort_keys=True)}


# ---------------------------------------------------------------- state -> messages
def clock_message(t_s: float) -> Message:
    """``/clock``: ``rosgraph_msgs/Clock`` at simulation time ``t_s`` (s)."""
    return {"clock": stamp(t_s)}


def ship_messages(ship: ShipState, origin: tuple[float, float]) -> dict[str, Message]:
    """The five ``/ship/*`` messages of one ship snapshot; ``origin`` = UTM (m) of frame ``enu``."""
    x, y = to_enu((ship.x_m, ship.y_m), origin)
    return {
        "/ship/fix": _navsatfix(ship.t_s, FRAME_SHIP, ship.lat, ship.lon),
        "/ship/pose": {
            "header": header(ship.t_s, FRAME_ENU),
            "pose": _pose(x, y, 0.0, quaternion_from_heading(ship.heading_deg)),
        },
        "/ship/speed_kn": {"data": float(ship.speed_kn)},
        "/ship/heading_deg": {"data": float(ship.heading_deg)},
        "/ship/source_level": multi_array(ship.source_band_db, ["band_hz"]),
    }


def _level_colour(level_db: float) -> Message:
    """Blue (quiet, <= 100 dB re 1 uPa) to red (loud, >= 160 dB re 1 uPa)."""
    f = 0.0 if not math.isfinite(level_db) else min(max((level_db - 100.0) / 60.0, 0.0), 1.0)
    return {"r": f, "g": 0.2, "b": 1.0 - f, "a": 0.9}


def whale_markers(whales: WhalesState, origin: tuple[float, float]) -> Message:
    """``/whales/markers``: a DELETEALL, then per whale a sphere (``text`` = id) and a text label."""
    xy = to_enu(whales.xy_m, origin).reshape(-1, 2)
    h = header(whales.t_s, FRAME_ENU)
    d = WHALE_MARKER_DIAMETER_M
    markers: list[Message] = [{"header": h, "ns": "", "id": 0, "action": MARKER_DELETEALL}]
    for i, whale_id in enumerate(whales.ids):
        z = -float(whales.depth_m[i])
        level = float(whales.received_db[i]) if whales.received_db.size > i else float("nan")
        detected = bool(whales.detected[i]) if i < len(whales.detected) else False
        colour = {"r": 1.0, "g": 0.85, "b": 0.0, "a": 0.9} if detected else _level_colour(level)
        markers.append({
            "header": h, "ns": WHALE_MARKER_NS, "id": i, "type": MARKER_SPHERE, "action": MARKER_ADD,
            "pose": _pose(xy[i, 0], xy[i, 1], z), "scale": {"x": d, "y": d, "z": d},
            "color": colour, "text": whale_id,
        })  # fmt: skip
        label = f"{whale_id} {level:.0f} dB" if math.isfinite(level) else whale_id
        markers.append({
            "header": h, "ns": WHALE_LABEL_NS, "id": i, "type": MARKER_TEXT, "action": MARKER_ADD,
            "pose": _pose(xy[i, 0], xy[i, 1], z + 1.5 * d), "scale": {"x": 0.0, "y": 0.0, "z": 1.5 * d},
            "color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0}, "text": label,
        })  # fmt: skip
    return {"markers": markers}


def whales_messages(whales: WhalesState, origin: tuple[float, float]) -> dict[str, Message]:
    """The five ``/whales/*`` messages of one whales snapshot; ``origin`` = UTM (m) of frame ``enu``."""
    xy = to_enu(whales.xy_m, origin).reshape(-1, 2)
    n = whales.n
    band = np.asarray(whales.received_band_db, dtype=float).reshape(n, -1)
    return {
        "/whales/poses": {
            "header": header(whales.t_s, FRAME_ENU),
            "poses": [_pose(xy[i, 0], xy[i, 1], -float(whales.depth_m[i])) for i in range(n)],
        },
        "/whales/markers": whale_markers(whales, origin),
        "/whales/received_level": multi_array(whales.received_db, ["whale"]),
        "/whales/received_band_level": multi_array(band, ["whale", "band_hz"]),
        "/whales/cumulative_sel": multi_array(whales.cumulative_sel_db, ["whale"]),
    }


def route_message(
    times_s: ArrayLike, xy_m: ArrayLike, origin: tuple[float, float], stamp_t_s: float = 0.0
) -> Message:
    """``/planner/route``: ``nav_msgs/Path`` through a voyage's leg boundaries.

    ``times_s`` (s from departure) and ``xy_m`` (UTM m, (n+1, 2)) are a
    :class:`~mute_console.voyage.Voyage`'s ``times_s``/``xy_m``; each pose is
    stamped with its planned time, oriented along the leg it starts (the last
    along the last leg). ``stamp_t_s`` stamps the path itself (when it was planned).
    """
    t = np.asarray(times_s, dtype=float)
    xy = to_enu(xy_m, origin).reshape(-1, 2)
    if t.shape != (xy.shape[0],):
        raise ValueError(f"route needs one time per position: {t.shape} vs {xy.shape}")
    d = np.diff(xy, axis=0)
    headings = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0 if len(d) else np.zeros(1)
    headings = np.append(headings, headings[-1])
    poses = [
        {
            "header": header(t[i], FRAME_ENU),
            "pose": _pose(xy[i, 0], xy[i, 1], 0.0, quaternion_from_heading(h)),
        }
        for i, h in enumerate(headings[: len(t)])
    ]
    return {"header": header(stamp_t_s, FRAME_ENU), "poses": poses}


def route_voyage(plan: Any) -> Any:
    """The voyage a plan's route shows: ``plan.active_voyage`` if it has one, else ``plan.optimal``."""
    voyage = getattr(plan, "active_voyage", None)
    return voyage if voyage is not None else getattr(plan, "optimal", None)


def voyage_route_message(voyage: Any, origin: tuple[float, float], stamp_t_s: float = 0.0) -> Message:
    """:func:`route_message` of a :class:`~mute_console.voyage.Voyage`."""
    return route_message(voyage.times_s, voyage.xy_m, origin, stamp_t_s)


def replan_message(status: ReplanStatus) -> Message:
    """``/planner/status``: the replan status as JSON in a ``std_msgs/String``."""
    return _json_string(status)


def constraints_message(constraints: Constraints) -> Message:
    """``/planner/constraints``: the voyage constraints (h, kn) as JSON in a ``std_msgs/String``."""
    return _json_string(constraints)


def notice_message(notice: Notice) -> Message:
    """``/twin/notice``: an operator notice as JSON in a ``std_msgs/String``."""
    return _json_string(notice)


# ---------------------------------------------------------------- inputs -> state
def _get(msg: Any, name: str) -> Any:
    return msg[name] if isinstance(msg, dict) else getattr(msg, name)


def ship_fix_from_message(
    fix: Any, heading_deg: float | None = None, speed_kn: float | None = None
) -> ShipFix:
    """A :class:`ShipFix` from a ``/ship/external_fix`` ``NavSatFix`` (dict or rclpy message).

    A zero stamp means "now" (``t_s`` None).
    """
    t_s = stamp_to_s(_get(_get(fix, "header"), "stamp"))
    return ShipFix(
        lat=float(_get(fix, "latitude")),
        lon=float(_get(fix, "longitude")),
        heading_deg=heading_deg,
        speed_kn=speed_kn,
        t_s=t_s if t_s > 0.0 else None,
    )


def detection_from_message(fix: Any) -> WhaleDetection:
    """A :class:`WhaleDetection` from a ``/whales/detections`` NavSatFix (frame_id = id, altitude = -depth).

    A zero stamp means "now" (``t_s`` None); a NaN or non-negative altitude gives the default depth.
    """
    h = _get(fix, "header")
    whale_id = str(_get(h, "frame_id")).strip()
    if not whale_id:
        from mute_console.errors import MuteError

        raise MuteError("whale detection without an id: set header.frame_id to the whale id")
    t_s = stamp_to_s(_get(h, "stamp"))
    altitude = float(_get(fix, "altitude"))
    kwargs: dict[str, Any] = {}
    if math.isfinite(altitude) and altitude < 0.0:
        kwargs["depth_m"] = -altitude
    return WhaleDetection(
        whale_id=whale_id,
        lat=float(_get(fix, "latitude")),
        lon=float(_get(fix, "longitude")),
        t_s=t_s if t_s > 0.0 else None,
        **kwargs,
    )


def detection_message(detection: WhaleDetection, t_s: float | None = None) -> Message:
    """The ``/whales/detections`` message of a detection (what a PAM system would publish)."""
    when = detection.t_s if detection.t_s is not None else (t_s or 0.0)
    return _navsatfix(when, detection.whale_id, detection.lat, detection.lon, -detection.depth_m)


def external_fix_message(fix: ShipFix, t_s: float | None = None) -> Message:
    """The ``/ship/external_fix`` message of a ship fix (what a bridge system would publish)."""
    when = fix.t_s if fix.t_s is not None else (t_s or 0.0)
    return _navsatfix(when, FRAME_SHIP, fix.lat, fix.lon)
