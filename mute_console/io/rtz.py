"""RTZ (IEC 61174 route exchange format, version 1.1) export of a planned voyage for ECDIS.

The document follows the RTZ 1.1 schema (namespace ``http://www.cirm.org/RTZ/1/1``):

* ``routeInfo``: route name, author, status (decision support, not for
  navigation until checked by the bridge), validity period (departure to
  arrival, UTC), vessel name and speed window (kn), optimisation method;
* ``waypoints``: one ``waypoint`` per schedule row (id 1..n, name, WGS84
  ``position``), each but the first with the ``leg`` that ends at it
  (``geometryType="Loxodrome"``, the leg speed as ``speedMin``/``speedMax``, kn,
  and the leg's course and distance in ``legInfo``);
* ``schedules``: one ``schedule`` with a ``calculated`` part: per waypoint the
  ``etd`` (departure) or ``eta`` (UTC, ISO 8601) and the ``speed`` (kn) of the
  leg ending there.

Positions are written with 7 decimals (about 1 cm), times to the second.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from mute_console.outputs import atomic_path
from mute_console.planning.schedule import Schedule

RTZ_NAMESPACE = "http://www.cirm.org/RTZ/1/1"
RTZ_VERSION = "1.1"
ROUTE_STATUS = "MUTE quiet-voyage plan: decision support, check before use for navigation"


def _num(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def rtz_document(
    schedule: Schedule,
    *,
    route_name: str | None = None,
    vessel_name: str | None = None,
    speed_range_kn: tuple[float, float] | None = None,
    method: str = "",
) -> ET.ElementTree[ET.Element]:
    """The RTZ 1.1 document of ``schedule`` (see the module doc)."""
    ET.register_namespace("", RTZ_NAMESPACE)
    q = f"{{{RTZ_NAMESPACE}}}"
    route = ET.Element(f"{q}route", {"version": RTZ_VERSION})
    info = {
        "routeName": route_name or f"{schedule.scenario} quiet voyage",
        "routeAuthor": "MUTE console",
        "routeStatus": ROUTE_STATUS,
        "validityPeriodStart": _utc(schedule.rows[0].eta_utc),
        "validityPeriodStop": _utc(schedule.rows[-1].eta_utc),
    }
    if vessel_name:
        info["vesselName"] = vessel_name
    if speed_range_kn is not None:
        info["vesselServiceMin"] = _num(speed_range_kn[0], 2)
        info["vesselServiceMax"] = _num(speed_range_kn[1], 2)
        info["vesselSpeedMax"] = _num(speed_range_kn[1], 2)
    if method:
        info["optimizationMethod"] = method
    ET.SubElement(route, f"{q}routeInfo", info)
    waypoints = ET.SubElement(route, f"{q}waypoints")
    for r in schedule.rows:
        wp = ET.SubElement(
            waypoints, f"{q}waypoint", {"id": str(r.waypoint + 1), "name": r.name, "revision": "0"}
        )
        ET.SubElement(wp, f"{q}position", {"lat": _num(r.lat, 7), "lon": _num(r.lon, 7)})
        if r.waypoint > 0 and r.speed_kn is not None:
            ET.SubElement(
                wp,
                f"{q}leg",
                {
                    "geometryType": "Loxodrome",
                    "speedMin": _num(r.speed_kn, 3),
                    "speedMax": _num(r.speed_kn, 3),
                    "legInfo": f"{r.kind}: {r.leg_distance_nm:.2f} NM, course {r.course_deg:05.1f} deg, "
                    f"{r.speed_kn:.2f} kn; exposure so far {r.cumulative_exposure_share * 100:.1f} %",
                },
            )
    schedules = ET.SubElement(route, f"{q}schedules")
    sched = ET.SubElement(schedules, f"{q}schedule", {"id": "1", "name": "MUTE quiet schedule"})
    calculated = ET.SubElement(sched, f"{q}calculated")
    for r in schedule.rows:
        attrs = {"waypointId": str(r.waypoint + 1)}
        if r.waypoint == 0:
            attrs["etd"] = _utc(r.eta_utc)
        else:
            attrs["eta"] = _utc(r.eta_utc)
            if r.speed_kn is not None:
                attrs["speed"] = _num(r.speed_kn, 3)
        ET.SubElement(calculated, f"{q}scheduleElement", attrs)
    tree: ET.ElementTree[ET.Element] = ET.ElementTree(route)
    ET.indent(tree, space="  ")
    return tree


def _utc(iso: str) -> str:
    return iso if iso.endswith("Z") else iso.replace("+00:00", "Z")


def rtz_bytes(schedule: Schedule, **kw: Any) -> bytes:
    """The RTZ document as UTF-8 bytes with an XML declaration (``kw`` as :func:`rtz_document`)."""
    tree = rtz_document(schedule, **kw)
    return ET.tostring(tree.getroot(), encoding="UTF-8", xml_declaration=True) + b"\n"


def write_rtz(schedule: Schedule, path: str | Path, **kw: Any) -> Path:
    """Write ``schedule`` as RTZ 1.1 to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(rtz_bytes(schedule, **kw))
    return Path(path)
