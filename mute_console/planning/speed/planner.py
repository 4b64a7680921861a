"""Entry points: build the speed problem for a scenario and run the selected optimiser."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from mute_console.acoustics.tl_field import AnalyticField, TransmissionLossField
from mute_console.errors import MuteError
from mute_console.planning.exposure import sample_times_s
from mute_console.planning.speed.dp import DPSettings, optimise_dp
from mute_console.planning.speed.ga import GASettings, optimise_ga
from mute_console.planning.speed.problem import DEFAULT_GRID_STEP_M, SpeedProblem
from mute_console.planning.speed.result import GAProgress, MMIteration, SpeedResult
from mute_console.planning.speed.whales import WhaleSource
from mute_console.scenario import Scenario
from mute_console.whales.motion import WhaleTracks

if TYPE_CHECKING:
    from mute_console.data.environment import Environment


SpeedProgressFn = Callable[[GAProgress | MMIteration], None]
"""Told each GA generation (:class:`GAProgress`) or DP pass (:class:`MMIteration`)."""


def optimise_speeds(
    problem: SpeedProblem,
    method: Literal["dp", "ga"] = "dp",
    ga: GASettings | None = None,
    dp: DPSettings | None = None,
    initial: ArrayLike | None = None,
    *,
    on_progress: SpeedProgressFn | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> SpeedResult:
    """Run the selected optimiser (``ga`` or ``dp``) on ``problem``; ``initial`` (kn) warm-starts it.

    ``on_progress`` is told each generation or pass; ``cancelled()`` true stops the optimiser,
    which returns the best speeds so far (``info["termination"] == "cancelled"``).
    """
    x0 = None if initial is None else np.asarray(initial, dtype=float)
    if method == "dp":
        return optimise_dp(problem, dp, x0, on_progress=on_progress, cancelled=cancelled)
    if method == "ga":
        return optimise_ga(problem, ga, x0, on_progress=on_progress, cancelled=cancelled)
    raise MuteError(f"unknown speed optimiser {method!r}; choose 'ga' or 'dp'")


def ga_settings_for_scenario(scenario: Scenario, progress_bar: bool = False) -> GASettings:
    """GA settings from ``scenario.optimizer`` (population, generations, time budget, seed)."""
    o = scenario.optimizer
    return GASettings(
        population=o.population,
        max_generations=o.max_generations,
        time_budget_s=o.time_budget_s,
        seed=o.seed,
        progress_bar=progress_bar,
    )


def speed_problem_for_scenario(
    scenario: Scenario,
    env: Environment,
    field: TransmissionLossField | None = None,
    *,
    route_xy_m: ArrayLike | None = None,
    whales: WhaleSource | WhaleTracks | None = None,
    substeps: int = 10,
    grid_step_m: float = DEFAULT_GRID_STEP_M,
    tables_from: SpeedProblem | None = None,
    cancelled: Callable[[], bool] | None = None,
    on_progress: Callable[[float], None] | None = None,
) -> SpeedProblem:
    """The speed problem of ``scenario`` along ``route_xy_m`` (default: the baseline lane track).

    Whales default to :func:`whales_for_scenario` at the exposure sample
    times (the same times as the baseline voyage's, since legs have fixed
    durations); the field defaults to :class:`AnalyticField` at the
    scenario's source depth. ``tables_from``, ``cancelled``, ``on_progress``: see
    :class:`SpeedProblem`.
    """
    from mute_console.planning.baseline import scenario_track_xy

    route = scenario_track_xy(scenario, env) if route_xy_m is None else route_xy_m
    ship = scenario.ship
    field = field or AnalyticField(source_depth_m=scenario.environment.source_depth_m)
    if whales is None:
        from mute_console.whales import whales_for_scenario

        dt = scenario.leg_duration_s
        times = sample_times_s(np.arange(scenario.voyage.n_legs) * dt, dt, substeps)
        whales = whales_for_scenario(scenario, env, times)
    return SpeedProblem(
        route, scenario.voyage.eta_h, scenario.voyage.n_legs, ship.speed_min_kn, ship.speed_max_kn,
        ship.je_class, ship.length_m, whales, field,
        weighting=scenario.environment.weighting, substeps=substeps,
        distance_tolerance_m=scenario.voyage.distance_tolerance_m, grid_step_m=grid_step_m,
        tables_from=tables_from, constraints=scenario.speed_constraints(), cancelled=cancelled,
        on_progress=on_progress,
    )  # fmt: skip


def optimise_scenario_speeds(
    scenario: Scenario,
    problem: SpeedProblem,
    method: Literal["dp", "ga"] | None = None,
    progress_bar: bool = False,
    initial: ArrayLike | None = None,
    *,
    on_progress: SpeedProgressFn | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> SpeedResult:
    """Optimise ``problem`` with ``scenario.optimizer`` (its ``speed_optimizer`` unless ``method``)."""
    chosen = method or scenario.optimizer.speed_optimizer
    settings = ga_settings_for_scenario(scenario, progress_bar=progress_bar)
    return optimise_speeds(
        problem, chosen, settings, initial=initial, on_progress=on_progress, cancelled=cancelled
    )
