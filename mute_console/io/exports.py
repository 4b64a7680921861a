"""Route exports of a plan for the bridge: ``plan.rtz`` (IEC 61174 RTZ 1.1) and ``plan.gpx`` (GPX 1.1)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mute_console.errors import MuteError
from mute_console.planning.schedule import Schedule

if TYPE_CHECKING:
    from mute_console.planning.plan import Plan

EXPORT_FORMATS: tuple[str, ...] = ("rtz", "gpx")


def parse_formats(text: str) -> tuple[str, ...]:
    """``"rtz,gpx"`` -> ``("rtz", "gpx")``; an unknown or empty name is a :class:`MuteError`."""
    names = tuple(dict.fromkeys(p.strip().lower() for p in str(text).split(",") if p.strip()))
    bad = [n for n in names if n not in EXPORT_FORMATS]
    if not names or bad:
        shown = ", ".join(bad) if bad else "nothing"
        raise MuteError(f"--export: {shown[:40]} is not a format; give rtz, gpx or rtz,gpx")
    return names


def export_options(plan: Plan) -> dict[str, object]:
    """What the RTZ routeInfo says about the ship and the method."""
    sc = plan.scenario
    return {
        "vessel_name": sc.ship.name,
        "speed_range_kn": (sc.ship.speed_min_kn, sc.ship.speed_max_kn),
        "method": (
            f"minimum mean whale SEL (J_s): {plan.route.planner} route, {plan.speed.method.upper()} speeds"
        ),
    }


def export_bytes(plan: Plan, schedule: Schedule, fmt: str) -> bytes:
    """The plan's route and schedule in ``fmt`` (``rtz`` or ``gpx``) as file content."""
    if fmt == "rtz":
        from mute_console.io.rtz import rtz_bytes

        return rtz_bytes(schedule, **export_options(plan))
    if fmt == "gpx":
        from mute_console.io.gpx import gpx_text

        return gpx_text(schedule).encode("utf-8")
    raise MuteError(f"unknown export format {fmt!r}; choose one of {', '.join(EXPORT_FORMATS)}")


def write_exports(plan: Plan, schedule: Schedule, out: Path, formats: tuple[str, ...]) -> dict[str, str]:
    """Write ``out/plan.<fmt>`` for each format, atomically; the paths written by format."""
    from mute_console.outputs import atomic_path

    written: dict[str, str] = {}
    for fmt in formats:
        path = out / f"plan.{fmt}"
        data = export_bytes(plan, schedule, fmt)
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
        written[fmt] = str(path)
    return written
