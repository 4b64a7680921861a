"""A :class:`~mute_console.planning.plan.Plan` rebuilt around a given optimal voyage (a stored plan).

The optimal voyage comes from elsewhere (``plan.json``, read by
:mod:`mute_console.io.plan_file`); the rest of the plan is rebuilt from the
scenario with the same models ``mute plan`` uses: the baseline voyage, the
whales (deterministic for the scenario's seed, at the plan's exposure sample
times) and both exposures. The route is the voyage's own polyline (its leg
boundaries lie on the planned route). A voyage the scenario's ship cannot
sail (speeds, land, another ETA or leg count) is a one-line MuteError.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.data.environment import Environment
from mute_console.data.geo import METRES_PER_NM
from mute_console.errors import MuteError
from mute_console.planning.ais import AisReader
from mute_console.planning.baseline import baseline_voyage
from mute_console.planning.exposure import sample_voyage
from mute_console.planning.plan import SUBSTEPS, Plan, scenario_exposure
from mute_console.planning.route import RoutePlan
from mute_console.planning.speed.result import SpeedResult
from mute_console.scenario import Scenario
from mute_console.voyage import Voyage
from mute_console.whales import whales_for_scenario

SPEED_TOLERANCE_KN = 0.05
"""Slack on the ship's speed limits for speeds read back from a file (kn)."""


MAX_DRY_FRACTION = 0.05
"""Share of a loaded route's samples that may fall on land cells of the 200 m grid (harbour edges)."""


def check_voyage_for_ship(voyage: Voyage, scenario: Scenario, env: Environment, source: str) -> None:
    """A loaded voyage must be sailable by the scenario's ship: speeds within its limits, in water."""
    ship = scenario.ship
    lo, hi = ship.speed_min_kn - SPEED_TOLERANCE_KN, ship.speed_max_kn + SPEED_TOLERANCE_KN
    bad = np.flatnonzero((voyage.speeds_kn < lo) | (voyage.speeds_kn > hi))
    if bad.size:
        i = int(bad[0])
        raise MuteError(
            f"{source}: legs[{i}].speed_kn {voyage.speeds_kn[i]:.4g} kn is outside the ship's "
            f"{ship.speed_min_kn:g}-{ship.speed_max_kn:g} kn ({bad.size} leg(s))"
        )
    dt_h = np.diff(voyage.times_s) / 3600.0
    ground_kn = np.hypot(*np.diff(voyage.xy_m, axis=0).T) / METRES_PER_NM / dt_h
    bad = np.flatnonzero(ground_kn > hi * 1.5 + 1.0)
    if bad.size:
        i = int(bad[0])
        raise MuteError(
            f"{source}: legs[{i}] covers {ground_kn[i]:.4g} kn over ground, far above the ship's "
            f"{ship.speed_max_kn:g} kn ({bad.size} leg(s))"
        )
    samples = sample_voyage(voyage, SUBSTEPS)
    wet = np.asarray(env.is_water_xy(samples.ship_xy_m[:, 0], samples.ship_xy_m[:, 1]), dtype=bool)
    if np.mean(~wet) > MAX_DRY_FRACTION:
        k = int(np.flatnonzero(~wet)[0])
        raise MuteError(
            f"{source}: the route crosses land or leaves the bathymetry grid ({int((~wet).sum())} of "
            f"{wet.size} samples, first at t = {samples.times_s[k] / 3600:.2f} h)"
        )


def plan_from_voyage(
    optimal: Voyage,
    scenario: Scenario,
    env: Environment,
    field: TransmissionLossField,
    *,
    source: str,
    route_planner: str = "unknown",
    speed_optimizer: str = "unknown",
    optimiser_j_s_db: float | None = None,
    route_length_m: float | None = None,
    info: dict[str, Any] | None = None,
    read_ais: AisReader | None = None,
) -> Plan:
    """The :class:`Plan` of ``scenario`` whose optimal voyage is ``optimal``.

    ``source`` names where the voyage came from in error messages;
    ``route_planner``, ``speed_optimizer``, ``optimiser_j_s_db`` (dB re 1 uPa^2 h)
    and ``route_length_m`` (m; default: the voyage's polyline) are what the
    stored plan says about itself; ``info`` goes into the speed result.
    ``read_ais`` reads the scenario's AIS baseline (baseline kind ``ais``).
    """
    eta_h = scenario.voyage.eta_h
    if abs(optimal.times_s[0]) > 1e-6 or abs(optimal.eta_h - eta_h) > 1e-6:
        raise MuteError(
            f"{source}: its voyage runs {optimal.times_s[0]:.1f}-{optimal.times_s[-1]:.1f} s, "
            f"but {scenario.name} "
            f"departs at 0 s with ETA {eta_h:g} h ({eta_h * 3600:.1f} s)"
        )
    check_voyage_for_ship(optimal, scenario, env, source)
    baseline = baseline_voyage(scenario, env, read_ais)
    samples = sample_voyage(optimal, SUBSTEPS)
    base_samples = sample_voyage(baseline, SUBSTEPS)
    if not np.allclose(samples.times_s, base_samples.times_s):
        raise MuteError(
            f"{source}: its {optimal.n_legs} legs do not match {scenario.name}'s {scenario.voyage.n_legs} "
            "fixed-duration legs"
        )
    whales = whales_for_scenario(scenario, env, samples.times_s)
    opt_exp = scenario_exposure(scenario, samples, whales, field)
    base_exp = scenario_exposure(scenario, base_samples, whales, field)
    length_m = float(np.sum(np.hypot(*np.diff(optimal.xy_m, axis=0).T)))
    route = RoutePlan(
        waypoints_xy_m=optimal.xy_m.copy(),
        cost=math.nan,
        exposure=math.nan,
        length_weight=math.nan,
        planner=route_planner,
        status=f"loaded from {source} (route = the voyage's leg boundaries)",
        solve_time_s=0.0,
    )
    speed = SpeedResult(
        method=speed_optimizer,
        speeds_kn=optimal.speeds_kn.copy(),
        voyage=optimal,
        j_s_db=opt_exp.j_s_db if optimiser_j_s_db is None else float(optimiser_j_s_db),
        sel_db=opt_exp.sel_db.copy(),
        tdt_m=float(optimal.tdt_nm * METRES_PER_NM),
        route_length_m=length_m if route_length_m is None else float(route_length_m),
        eta_h=optimal.eta_h,
        start_time_s=0.0,
        timings_s={},
        info=dict(info or {}),
    )
    return Plan(
        scenario=scenario,
        baseline=baseline,
        baseline_exposure=base_exp,
        optimal=optimal,
        optimal_exposure=opt_exp,
        route=route,
        speed=speed,
        whales=whales,
        field_name=field.name,
        timings_s={},
    )
