"""GPX 1.1 export of a planned voyage (with ``gpxpy``), for chart plotters, GIS and everything else.

The file holds one route (``rte``) whose points are the schedule's waypoints
(WGS84, 7 decimals) with the ETA as the point's ``time`` (UTC) and, in the
point's description, the leg ending there (NM, course deg, speed kn) and the
cumulative exposure share; and one track (``trk``) with the same points and
times, for tools that only read tracks.
"""

from __future__ import annotations

from pathlib import Path

import gpxpy
import gpxpy.gpx

from mute_console.outputs import atomic_path
from mute_console.planning.schedule import Schedule


def gpx_document(schedule: Schedule, name: str | None = None) -> gpxpy.gpx.GPX:
    """The GPX document of ``schedule`` (route + track, see the module doc)."""
    gpx = gpxpy.gpx.GPX()
    gpx.creator = "MUTE console"
    title = name or f"{schedule.scenario} quiet voyage"
    gpx.name = title
    gpx.description = (
        f"departure {schedule.rows[0].eta_utc} ({schedule.departure_source}), "
        f"arrival {schedule.rows[-1].eta_utc}; decision support, check before use for navigation"
    )
    route = gpxpy.gpx.GPXRoute(name=title)
    segment = gpxpy.gpx.GPXTrackSegment()
    times = schedule.times_utc()
    for r, t in zip(schedule.rows, times, strict=True):
        leg = (
            "departure"
            if r.speed_kn is None
            else f"leg {r.leg_distance_nm:.2f} NM, course {r.course_deg:05.1f} deg, {r.speed_kn:.2f} kn"
        )
        desc = f"{leg}; exposure so far {r.cumulative_exposure_share * 100:.1f} %"
        when = t.replace(microsecond=0)
        route.points.append(gpxpy.gpx.GPXRoutePoint(r.lat, r.lon, time=when, name=r.name, description=desc))
        segment.points.append(gpxpy.gpx.GPXTrackPoint(r.lat, r.lon, time=when, name=r.name))
    gpx.routes.append(route)
    track = gpxpy.gpx.GPXTrack(name=title)
    track.segments.append(segment)
    gpx.tracks.append(track)
    return gpx


def gpx_text(schedule: Schedule, name: str | None = None) -> str:
    """The GPX 1.1 document as text."""
    return gpx_document(schedule, name).to_xml(version="1.1")


def write_gpx(schedule: Schedule, path: str | Path, name: str | None = None) -> Path:
    """Write ``schedule`` as GPX 1.1 to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(gpx_text(schedule, name), encoding="utf-8")
    return Path(path)
