"""Route planning for a scenario: cost raster from the TL field and whales, then BIT* (or the fixed track)."""

from __future__ import annotations

import numpy as np

from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.data.environment import Environment, point_xy
from mute_console.data.geo import METRES_PER_NM, polyline_length_m
from mute_console.planning.baseline import scenario_track_xy
from mute_console.planning.route.bitstar import DEFAULT_LENGTH_WEIGHT, RoutePlan, plan_route
from mute_console.planning.route.raster import DEFAULT_CELL_M, CostRaster, exposure_cost_raster
from mute_console.scenario import Scenario
from mute_console.whales.motion import WhaleTracks


def nominal_speed_kn(scenario: Scenario, track_length_nm: float | None = None) -> float:
    """Speed (kn) for the route cost's source level: TDT (or track length) / ETA, within the speed bounds."""
    tdt = scenario.baseline.tdt_nm if scenario.baseline.tdt_nm is not None else track_length_nm
    if tdt is None:
        return 0.5 * (scenario.ship.speed_min_kn + scenario.ship.speed_max_kn)
    return float(np.clip(tdt / scenario.voyage.eta_h, scenario.ship.speed_min_kn, scenario.ship.speed_max_kn))


def cost_raster_for_scenario(
    scenario: Scenario,
    env: Environment,
    field: TransmissionLossField,
    whale_tracks: WhaleTracks,
    cell_m: float = DEFAULT_CELL_M,
) -> CostRaster:
    """The exposure density raster over the lane corridor for ``scenario``'s ship at its nominal speed."""
    track = scenario_track_xy(scenario, env)
    length_nm = polyline_length_m(track) / METRES_PER_NM
    return exposure_cost_raster(
        env.corridor,
        field,
        whale_tracks.xy_m,
        whale_tracks.depth_m,
        scenario.ship.je_class,
        scenario.ship.length_m,
        nominal_speed_kn(scenario, length_nm),
        cell_m=cell_m,
        weighting=scenario.environment.weighting,
    )


def route_for_scenario(
    scenario: Scenario,
    env: Environment,
    field: TransmissionLossField,
    whale_tracks: WhaleTracks,
    time_budget_s: float | None = None,
    *,
    length_weight: float = DEFAULT_LENGTH_WEIGHT,
    cost_raster: CostRaster | None = None,
) -> RoutePlan:
    """The scenario's route, departure to destination (UTM m).

    ``voyage.route == 'fixed'``: the baseline track (:func:`scenario_track_xy`),
    scored with the same cost. Otherwise BIT* with
    ``optimizer.route_time_budget_s`` (or ``time_budget_s``, s) and
    ``optimizer.seed``.
    """
    raster = (
        cost_raster
        if cost_raster is not None
        else cost_raster_for_scenario(scenario, env, field, whale_tracks)
    )
    if scenario.voyage.route == "fixed":
        track = scenario_track_xy(scenario, env)
        exposure = raster.path_integral(track)
        length = polyline_length_m(track)
        return RoutePlan(
            waypoints_xy_m=track,
            cost=length_weight * length + exposure,
            exposure=exposure,
            length_weight=float(length_weight),
            planner="fixed",
            status="fixed route: baseline lane-centreline track (voyage.route = fixed)",
            solve_time_s=0.0,
            info={"raster": raster.info},
        )
    dep = point_xy(scenario.voyage.departure.lat, scenario.voyage.departure.lon)
    dst = point_xy(scenario.voyage.destination.lat, scenario.voyage.destination.lon)
    budget = float(time_budget_s if time_budget_s is not None else scenario.optimizer.route_time_budget_s)
    plan = plan_route(
        dep,
        dst,
        env,
        raster,
        scenario.ship.draft_m,
        scenario.ship.under_keel_clearance_m,
        time_budget_s=budget,
        seed=scenario.optimizer.seed,
        length_weight=length_weight,
    )
    plan.info["raster"] = raster.info
    return plan
