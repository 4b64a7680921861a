"""A small real twin case for the simulation-core tests: the first 30 NM out of Vancouver, DP speeds.

The scenario is built on the real environment (bathymetry, lanes, coastline):
departure at Vancouver Harbour, destination on the outbound centreline 30 NM
further, 20 legs, a fixed route (no BIT* search), two whales near the route
moving with the paper's linear model, analytic TL. Planned once per process.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from mute_console.acoustics.tl_field import AnalyticField, field_by_name
from mute_console.data.environment import Environment, load_environment
from mute_console.data.geo import utm_to_latlon
from mute_console.planning.baseline import scenario_track_xy
from mute_console.planning.plan import Plan, plan_scenario
from mute_console.scenario import Scenario, parse_scenario

DEPARTURE = {"lat": 49.2905, "lon": -123.0900}
LENGTH_NM = 30.0
MEAN_SPEED_KN = 11.0


@lru_cache(maxsize=1)
def env() -> Environment:
    return load_environment()


@lru_cache(maxsize=1)
def field() -> AnalyticField:
    f = field_by_name("analytic", 6.0)
    assert isinstance(f, AnalyticField)
    return f


def scenario_doc(**overrides: Any) -> dict[str, Any]:
    """The case as a scenario mapping; ``overrides`` replace top-level sections."""
    e = env()
    cl = e.centreline
    from mute_console.data.environment import point_xy

    x0, y0 = point_xy(DEPARTURE["lat"], DEPARTURE["lon"])
    s0 = float(cl.distance_along(x0, y0))
    x1, y1 = cl.point_at(s0 + LENGTH_NM * 1852.0)
    lat1, lon1 = utm_to_latlon(x1, y1)
    # whales 1.5 km north of the centreline at 10 NM and 20 NM
    wx, wy = cl.point_at([s0 + 10 * 1852.0, s0 + 20 * 1852.0])
    wlat, wlon = utm_to_latlon(wx, wy + 1500.0)
    doc: dict[str, Any] = {
        "name": "T30",
        "description": "test case: 30 NM out of Vancouver, two whales",
        "ship": {
            "name": "Test ship", "ship_class": "other", "length_ft": 684.97, "draft_m": 11.0,
            "speed_min_kn": 8.0, "speed_max_kn": 16.0,
        },
        "voyage": {
            "departure": DEPARTURE,
            "destination": {"lat": float(lat1), "lon": float(lon1)},
            "eta_h": LENGTH_NM / MEAN_SPEED_KN,
            "n_legs": 20,
            "distance_tolerance_m": 100.0,
            "route": "fixed",
        },
        "whales": {
            "source": "fixed",
            "fixed": [
                {"lat": float(wlat[0]), "lon": float(wlon[0]), "depth_m": 10.0},
                {"lat": float(wlat[1]), "lon": float(wlon[1]), "depth_m": 20.0},
            ],
            "seed": 3,
            "motion": "linear",
        },
        "environment": {"weighting": "none", "source_depth_m": 6.0},
        "optimizer": {"speed_optimizer": "dp", "seed": 0},
        "baseline": {"kind": "synthetic", "tdt_nm": LENGTH_NM},
    }  # fmt: skip
    doc.update(overrides)
    # the TDT is the track length departure -> destination (the departure lies just off the centreline)
    probe = parse_scenario(doc)
    track = scenario_track_xy(probe, e)
    import numpy as np

    doc["baseline"] = {
        "kind": "synthetic",
        "tdt_nm": float(np.sum(np.hypot(*np.diff(track, axis=0).T))) / 1852,
    }
    return doc


@lru_cache(maxsize=1)
def scenario() -> Scenario:
    return parse_scenario(scenario_doc(), source="T30")


@lru_cache(maxsize=1)
def plan() -> Plan:
    """The DP plan of the case (what ``mute plan`` predicts for it)."""
    return plan_scenario(scenario(), env(), field(), optimizer="dp")
