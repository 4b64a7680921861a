"""The plan artefact of ``mute plan --out DIR``: ``plan.json`` and ``plan.csv``, written and read here.

``plan.json`` is the plan summary (``mute plan --json``) plus ``legs``: the
optimal voyage leg by leg, each ``{"leg": i, ...}`` with the
:data:`LEG_FIELDS` (start/end times in s from departure, start/end lat/lon
in deg, speed in kn). ``plan.csv`` holds the same legs, one row each, with
the columns ``leg`` and :data:`LEG_FIELDS`.

Reading back (:func:`load_plan`) checks the document and its legs and hands
the voyage to :func:`mute_console.planning.rebuild.plan_from_voyage`, which
rebuilds the rest of the plan from the scenario. Anything that does not fit
(not JSON, missing or non-numeric fields, legs that do not join up, another
scenario, another ETA) is a one-line MuteError.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.data.environment import Environment
from mute_console.data.geo import METRES_PER_NM, latlon_to_utm, utm_to_latlon
from mute_console.errors import MuteError
from mute_console.io.ais import read_ais
from mute_console.outputs import atomic_path
from mute_console.planning.plan import Plan
from mute_console.planning.rebuild import plan_from_voyage
from mute_console.planning.schedule import Schedule
from mute_console.scenario import Scenario
from mute_console.voyage import Voyage

PLAN_JSON = "plan.json"
PLAN_CSV = "plan.csv"

LEG_FIELDS: tuple[str, ...] = (
    "t_start_s", "t_end_s", "lat_start", "lon_start", "lat_end", "lon_end", "speed_kn",
)  # fmt: skip
"""The values of one leg, in file order: times (s from departure), positions (deg), speed (kn)."""

MAX_PLAN_BYTES = 50_000_000
"""Largest plan.json read (bytes); a 2000-leg plan is about 0.5 MB."""


# ------------------------------------------------------------------ writing
def plan_legs(voyage: Voyage) -> list[dict[str, Any]]:
    """The voyage's legs as ``plan.json`` stores them: ``leg`` (0-based) and the :data:`LEG_FIELDS`."""
    lat, lon = utm_to_latlon(voyage.xy_m[:, 0], voyage.xy_m[:, 1])
    t, v = voyage.times_s, voyage.speeds_kn
    legs: list[dict[str, Any]] = []
    for i in range(voyage.n_legs):
        values = (t[i], t[i + 1], lat[i], lon[i], lat[i + 1], lon[i + 1], v[i])
        legs.append({"leg": i, **{k: float(x) for k, x in zip(LEG_FIELDS, values, strict=True)}})
    return legs


def write_plan(
    plan: Plan, out: Path, schedule: Schedule | None = None, extra: dict[str, Any] | None = None
) -> tuple[Path, Path]:
    """Write ``out/plan.json`` (summary, ``extra`` keys, optimal legs, ``schedule`` if given) and
    ``out/plan.csv`` (one row per leg) atomically."""
    legs = plan_legs(plan.optimal)
    doc: dict[str, Any] = {**plan.summary(), **(extra or {}), "legs": legs}
    if schedule is not None:
        doc["schedule"] = schedule.to_dict()
    json_path, csv_path = out / PLAN_JSON, out / PLAN_CSV
    with atomic_path(json_path) as tmp:
        tmp.write_text(json.dumps(doc, indent=2))
    with atomic_path(csv_path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["leg", *LEG_FIELDS])
        writer.writeheader()
        writer.writerows(legs)
    return json_path, csv_path


# ------------------------------------------------------------------ reading
def read_plan_document(path: str | Path) -> dict[str, Any]:
    """The parsed ``plan.json`` at ``path``; a missing or unreadable file is a MuteError."""
    p = Path(path)
    if not p.is_file():
        raise MuteError(f"plan file not found: {p}")
    if p.stat().st_size > MAX_PLAN_BYTES:
        raise MuteError(f"{p.name}: {p.stat().st_size} bytes is too large for a plan.json")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except RecursionError:
        raise MuteError(f"{p.name}: not a valid plan.json (nested too deeply)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MuteError(f"{p.name}: not a valid plan.json ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(doc, dict):
        raise MuteError(f"{p.name}: not a valid plan.json (top level must be an object)")
    return doc


def _is_number(value: Any) -> TypeGuard[float]:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _number(value: Any, where: str) -> float:
    if not _is_number(value):
        raise MuteError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def voyage_from_legs(legs: Any, source: str) -> Voyage:
    """The optimal :class:`Voyage` of ``plan.json``'s ``legs`` list (checked: contiguous, speeds > 0)."""
    if not isinstance(legs, list) or not legs:
        raise MuteError(f"{source}: 'legs' must be a non-empty list")
    rows = []
    for i, leg in enumerate(legs):
        if not isinstance(leg, dict):
            raise MuteError(f"{source}: legs[{i}] must be an object")
        missing = [k for k in LEG_FIELDS if k not in leg]
        if missing:
            raise MuteError(f"{source}: legs[{i}] is missing {', '.join(missing)}")
        rows.append([_number(leg[k], f"{source}: legs[{i}].{k}") for k in LEG_FIELDS])
    a = np.array(rows)
    t0, t1, la0, lo0, la1, lo1, v = a.T
    if np.any(t1 <= t0):
        raise MuteError(f"{source}: every leg must end after it starts (t_end_s > t_start_s)")
    if np.any(np.abs(t1[:-1] - t0[1:]) > 1e-6):
        raise MuteError(f"{source}: legs are not contiguous in time (t_end_s of a leg != next t_start_s)")
    if np.any(np.abs(la1[:-1] - la0[1:]) > 1e-7) or np.any(np.abs(lo1[:-1] - lo0[1:]) > 1e-7):
        raise MuteError(f"{source}: legs do not join up (end position of a leg != next start position)")
    if np.any(v <= 0):
        raise MuteError(f"{source}: leg speeds must be > 0 kn")
    if np.any(np.abs(np.r_[la0, la1[-1]]) > 90) or np.any(np.abs(np.r_[lo0, lo1[-1]]) > 180):
        raise MuteError(f"{source}: leg positions must be latitudes/longitudes in degrees")
    x, y = latlon_to_utm(np.r_[la0, la1[-1]], np.r_[lo0, lo1[-1]])
    return Voyage(
        times_s=np.r_[t0, t1[-1]],
        xy_m=np.column_stack([x, y]),
        speeds_kn=v.copy(),
        label="optimal (plan.json)",
        synthetic=True,
    )


def load_plan(
    path: str | Path, scenario: Scenario, env: Environment, field: TransmissionLossField
) -> tuple[Plan, dict[str, Any]]:
    """The :class:`Plan` stored in ``path`` for ``scenario`` and the raw document."""
    doc = read_plan_document(path)
    source = Path(path).name
    name = doc.get("scenario")
    if name != scenario.name:
        raise MuteError(f"{source} is a plan for scenario {name!r}, not {scenario.name!r}")
    optimal = voyage_from_legs(doc.get("legs"), source)
    route_nm = doc.get("route_nm")
    j_s = doc.get("optimiser_j_s_db")
    plan = plan_from_voyage(
        optimal, scenario, env, field,
        source=source,
        route_planner=str(doc.get("route_planner", "unknown")),
        speed_optimizer=str(doc.get("speed_optimizer", "unknown")),
        optimiser_j_s_db=float(j_s) if _is_number(j_s) else None,
        route_length_m=float(route_nm) * METRES_PER_NM if _is_number(route_nm) else None,
        info={"source": str(path)},
        read_ais=read_ais,
    )  # fmt: skip
    return plan, doc


def planned_sel_db(doc: dict[str, Any]) -> dict[str, float]:
    """The per-whale optimal SEL ``mute plan`` predicted (dB re 1 uPa^2 h), from its summary."""
    per = doc.get("per_whale_sel_db")
    if not isinstance(per, dict):
        return {}
    out: dict[str, float] = {}
    for wid, v in per.items():
        if isinstance(v, dict) and isinstance(v.get("optimal"), int | float):
            out[str(wid)] = float(v["optimal"])
    return out
