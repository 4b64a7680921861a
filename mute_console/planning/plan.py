"""Plan a scenario end to end: baseline voyage, whales, BIT* route, optimised speeds, comparison.

This is the decision engine behind ``mute plan``: given a scenario it returns
the voyage (route + speed per leg) that minimises the mean whale SEL J_s
under the voyage constraints, and the baseline voyage's exposure for the same
whales, computed with the same models.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from mute_console.acoustics.tl_field import TransmissionLossField, field_by_name
from mute_console.data.ais_fixes import AisReader
from mute_console.data.environment import Environment, load_environment
from mute_console.planning.baseline import baseline_voyage
from mute_console.planning.exposure import Exposure, VoyageSamples, sample_voyage, voyage_exposure
from mute_console.planning.route import RoutePlan, route_for_scenario
from mute_console.planning.speed import (
    GAProgress,
    MMIteration,
    SpeedProblem,
    SpeedResult,
    SpeedTablesCancelled,
    optimise_scenario_speeds,
    speed_problem_for_scenario,
)
from mute_console.scenario import Scenario
from mute_console.scenario_checks import check_against_environment
from mute_console.voyage import Voyage
from mute_console.whales import WhaleTracks, whales_for_scenario
from mute_console.whales.ids import whale_id

SUBSTEPS = 10
"""Exposure samples per leg, shared by the baseline assessment and the optimiser."""


@dataclass(frozen=True)
class Plan:
    """Baseline and optimised voyages of one scenario, with their exposures."""

    scenario: Scenario
    baseline: Voyage
    baseline_exposure: Exposure
    optimal: Voyage
    optimal_exposure: Exposure
    route: RoutePlan
    speed: SpeedResult
    whales: WhaleTracks
    field_name: str
    timings_s: dict[str, float] = field(default_factory=dict)
    whale_clock: WhaleTracks | None = None
    """The simulated tracks ``whales`` were taken from (a what-if resamples them at its own sample
    times, extended when it sails longer); None: ``whales`` themselves."""

    @property
    def clock(self) -> WhaleTracks:
        """The whales' simulated tracks (:attr:`whale_clock`, else :attr:`whales`)."""
        return self.whale_clock if self.whale_clock is not None else self.whales

    @property
    def delta_j_s_db(self) -> float:
        """Optimal minus baseline J_s (dB); negative is quieter."""
        return self.optimal_exposure.j_s_db - self.baseline_exposure.j_s_db

    def summary(self) -> dict[str, Any]:
        """The ``mute plan --json`` document."""

        def side(v: Voyage, e: Exposure) -> dict[str, Any]:
            return {
                "label": v.label,
                "synthetic": v.synthetic,
                "notes": dict(v.notes),
                "eta_h": v.eta_h,
                "tdt_nm": v.tdt_nm,
                "j_s_db": e.j_s_db,
                "speed_kn": {"min": float(v.speeds_kn.min()), "max": float(v.speeds_kn.max())},
            }

        return {
            "scenario": self.scenario.name,
            "baseline": side(self.baseline, self.baseline_exposure),
            "optimal": side(self.optimal, self.optimal_exposure),
            "delta_j_s_db": self.delta_j_s_db,
            "per_whale_sel_db": {
                whale_id(w): {"baseline": float(b), "optimal": float(o)}
                for w, (b, o) in enumerate(
                    zip(self.baseline_exposure.sel_db, self.optimal_exposure.sel_db, strict=True)
                )
            },
            "route_nm": self.route.length_nm,
            "route_planner": self.route.planner,
            "speed_optimizer": self.speed.method,
            "optimiser_j_s_db": self.speed.j_s_db,
            "distance_error_m": self.speed.distance_error_m,
            "propagation": self.field_name,
            "speed_orders": self.speed_orders_summary(),
            "timings_s": self.timings_s,
        }

    def speed_orders_summary(self) -> dict[str, Any]:
        """The operational limits planned with and how each voyage's speed profile fares under them."""
        from mute_console.planning.speed.constraints import SpeedConstraints, speed_orders, violations

        limits = self.scenario.speed_constraints()
        check = limits or SpeedConstraints()

        def profile(v: Voyage) -> dict[str, Any]:
            dt = float(np.median(v.leg_duration_s))
            steps = np.abs(np.diff(v.speeds_kn))
            return {
                "orders": len(speed_orders(v.speeds_kn, dt, check)),
                "speed_changes": int(np.sum(steps > 1e-6)),
                "largest_step_kn": float(steps.max()) if steps.size else 0.0,
                "violations": violations(v.speeds_kn, dt, limits) if limits is not None else [],
            }

        return {
            "limits": limits.to_dict() if limits is not None else None,
            "description": limits.describe()
            if limits is not None
            else "no operational limits (as the paper)",
            "baseline": profile(self.baseline),
            "optimal": profile(self.optimal),
        }


def scenario_exposure(
    scenario: Scenario, samples: VoyageSamples, whales: WhaleTracks, field: TransmissionLossField
) -> Exposure:
    """Exposure of the scenario's whales to its ship sampled at ``samples`` (same models everywhere)."""
    ship = scenario.ship
    return voyage_exposure(
        samples,
        ship.je_class,
        ship.length_m,
        whales.xy_m,
        whales.depth_m,
        field,
        scenario.environment.weighting,
    )


class PlanCancelled(Exception):
    """Raised by :func:`plan_scenario` when its ``cancelled()`` callback turns true."""


ProgressFn = Callable[[float, str], None]
"""``progress(fraction 0-1, message)``."""


SPEEDS_ONLY_FIELDS: tuple[tuple[str, str], ...] = (
    ("voyage", "eta_h"),
    ("ship", "speed_min_kn"),
    ("ship", "speed_max_kn"),
)
"""Scenario fields a what-if may change while keeping the previous plan's route (with the optimizer)."""


def speeds_only_change(before: Scenario, after: Scenario) -> bool:
    """True when ``after`` differs from ``before`` only in ETA, speed bounds, speed orders or optimiser."""
    a, b = before.model_dump(mode="json"), after.model_dump(mode="json")
    for doc in (a, b):
        for section, key in SPEEDS_ONLY_FIELDS:
            doc[section].pop(key, None)
        doc.pop("optimizer", None)
        doc.pop("speed_orders", None)
        doc.pop("description", None)
        doc.pop("name", None)
    return a == b


_RECENT: list[SpeedProblem] = []
"""The last speed problems planned in this process (at most :data:`RECENT_PROBLEMS`, most recent
last): tables to reuse."""
RECENT_PROBLEMS = 2

WHALE_CLOCK_MARGIN_H = 1.0
"""A plan simulates its whales this far past its ETA (h), so a what-if arriving up to that much later
resamples the same tracks; one sailing beyond them extends them this far past its own ETA."""


def _clock_times(times_s: np.ndarray, last_s: float) -> np.ndarray:
    """``times_s`` (s, at least two) continued at their last step to at least
    :data:`WHALE_CLOCK_MARGIN_H` past ``last_s`` (s)."""
    t = np.asarray(times_s, dtype=float)
    step = float(t[-1] - t[-2])
    end_s = last_s + WHALE_CLOCK_MARGIN_H * 3600.0
    extra = max(0, math.ceil((end_s - t[-1]) / step - 1e-9))
    return np.r_[t, t[-1] + step * np.arange(1, extra + 1)]


def forget_recent_problems() -> None:
    """Drop the speed problems kept for reuse (the next plan computes its tables)."""
    _RECENT.clear()


def _tables_source(route_xy: np.ndarray, sample_times_s: np.ndarray) -> SpeedProblem | None:
    """The recent speed problem to take tables from: one over the same route and sample times (its
    tables can be sliced), else the one over the same route with computed tables and the widest
    speed bounds (the widest windows to resample in time; the latest of equals);
    :class:`SpeedProblem` checks that the content matches."""
    same_route = [
        p
        for p in reversed(_RECENT)
        if p.route.xy_m.shape == np.shape(route_xy) and np.array_equal(p.route.xy_m, route_xy)
    ]
    for p in same_route:
        if p.sample_times_s.shape == sample_times_s.shape and np.array_equal(
            p.sample_times_s, sample_times_s
        ):
            return p
    return _widest_computed(same_route)


def _widest_computed(problems: list[SpeedProblem]) -> SpeedProblem | None:
    """The first of ``problems`` with computed (not interpolated) tables and the widest speed bounds."""
    computed = [p for p in problems if p.tables_interpolated == 0.0]
    return max(computed, key=lambda p: p.speed_max_kn - p.speed_min_kn, default=None)


def _remember(problem: SpeedProblem) -> None:
    if problem in _RECENT:
        _RECENT.remove(problem)
    _RECENT.append(problem)
    while len(_RECENT) > RECENT_PROBLEMS:
        keep = _widest_computed(_RECENT[::-1])  # drop the oldest, but not the one to resample from
        victim = next(p for p in _RECENT if p is not keep)
        _RECENT.remove(victim)


def prepare_what_ifs(
    plan: Plan,
    env: Environment,
    field: TransmissionLossField,
    cancelled: Callable[[], bool] | None = None,
) -> bool:
    """Compute and keep ``plan``'s speed tables, so a what-if on it resamples them instead of computing.

    For a plan that did not come from :func:`plan_scenario` in this process (the plan cache, a
    file): the same speed problem over its route and whale clock that planning it here would have
    kept. False when one is already kept; :class:`PlanCancelled` when ``cancelled()`` turns true.
    """
    samples = sample_voyage(plan.baseline, SUBSTEPS)
    if field.name != plan.field_name or _tables_source(plan.route.waypoints_xy_m, samples.times_s):
        return False
    try:
        problem = speed_problem_for_scenario(
            plan.scenario, env, field, route_xy_m=plan.route.waypoints_xy_m, whales=plan.clock,
            substeps=SUBSTEPS, cancelled=cancelled,
        )  # fmt: skip
    except SpeedTablesCancelled:
        raise PlanCancelled("what-if preparation cancelled") from None
    _remember(problem)
    return True


def what_if_whales(
    reuse: Plan, scenario: Scenario, env: Environment, times_s: np.ndarray
) -> tuple[WhaleTracks, WhaleTracks]:
    """The whales of a what-if on ``reuse``: ``(at times_s, their clock)``.

    The plan's own simulated tracks, resampled at the what-if's sample times ``times_s`` (s), so the
    what-if is judged against the same whales as the plan on screen (as the ETA trade-off does). A
    what-if that sails beyond the tracks' end simulates them again on the same clock extended at its
    step to :data:`WHALE_CLOCK_MARGIN_H` past the new end (same seed: the first part is the same).
    """
    clock = reuse.clock
    t = np.asarray(clock.times_s, dtype=float)
    if t.size >= 2 and t[-1] < float(times_s[-1]) - 1e-6:
        longer = whales_for_scenario(scenario, env, _clock_times(t, float(times_s[-1])))
        if not np.allclose(longer.xy_m[:, : t.size], clock.xy_m, rtol=0.0, atol=1e-6):
            fresh = whales_for_scenario(scenario, env, times_s)  # another whale model: start afresh
            return fresh, fresh
        clock = longer
    return clock.at_times(times_s), clock


def plan_scenario(
    scenario: Scenario,
    env: Environment | None = None,
    field: TransmissionLossField | None = None,
    optimizer: Literal["ga", "dp"] | None = None,
    progress: bool = False,
    *,
    on_progress: ProgressFn | None = None,
    cancelled: Callable[[], bool] | None = None,
    reuse: Plan | None = None,
    read_ais: AisReader | None = None,
    route: RoutePlan | None = None,
    objective_whales: WhaleTracks | None = None,
    route_whales: WhaleTracks | None = None,
    scenario_whales: WhaleTracks | None = None,
) -> Plan:
    """Plan ``scenario``: route with BIT* (or the locked baseline track), speeds with GA or DP.

    ``route``: sail this route instead of planning one (the ETA trade-off keeps the route planned at
    the scenario's ETA; for a fixed-route scenario it is the same route either way).

    ``progress`` shows the GA's progress bar on stderr. ``on_progress(fraction, message)`` is
    told each stage (baseline and whales 0 %, route 5 %, speed tables 25 %, speed optimiser
    45-95 %, the GA every generation against its generation and time budgets, exposures 95 %,
    done 100 %); ``cancelled()`` is checked between stages, GA generations and DP legs, and raises
    :class:`PlanCancelled` when true (the console's Cancel button).

    ``reuse`` (a what-if): a previous plan. When ``scenario`` differs from its scenario only in
    the ETA, the speed bounds or the optimiser (:func:`speeds_only_change`), its route is kept
    (the question is about the speed profile over the chosen route), its whales are kept (its
    simulated tracks, resampled at new sample times: :func:`what_if_whales`), its speeds
    warm-start the optimiser, and the speed tables come from a recent speed problem of this
    process over the same route: sliced when the sample times are the same and its windows cover
    the new bounds', resampled in time from its computed tables otherwise (another ETA; see
    :class:`SpeedProblem`). Otherwise ``reuse`` is ignored.

    ``read_ais`` reads the AIS file of a baseline of kind ``ais`` (``mute_console.io.ais.read_ais``).

    ``objective_whales``: the whales the route and the speeds are optimised for, at the
    baseline's sample times, instead of the scenario's (an ensemble of draws stacked:
    :func:`~mute_console.planning.ensemble.plan_expected`); the plan's exposures are
    still the scenario's whales'. ``route_whales``: the whales of the route's cost raster
    (positions only; default ``objective_whales``). ``scenario_whales``: the scenario's whales at the
    baseline's sample times instead of simulating them on those times (the ETA trade-off samples one
    simulation at every ETA); their times must be the sample times.
    """

    def report(fraction: float, message: str) -> None:
        if on_progress is not None:
            on_progress(float(np.clip(fraction, 0.0, 1.0)), message)

    def check() -> None:
        if cancelled is not None and cancelled():
            raise PlanCancelled("replan cancelled")

    timings: dict[str, float] = {}
    t = time.perf_counter()
    report(0.0, "checking the scenario")
    env = env or load_environment()
    check_against_environment(scenario, env)
    field = field or field_by_name("auto", scenario.environment.source_depth_m)
    what_if = reuse is not None and speeds_only_change(reuse.scenario, scenario)
    baseline = baseline_voyage(scenario, env, read_ais)
    samples = sample_voyage(baseline, SUBSTEPS)
    if scenario_whales is not None:
        t_w = np.asarray(scenario_whales.times_s)
        if t_w.shape != samples.times_s.shape or not np.allclose(t_w, samples.times_s, rtol=0.0, atol=1e-6):
            raise ValueError("scenario_whales must be sampled at the baseline's exposure sample times")
        whales = clock = scenario_whales
    elif (
        what_if
        and reuse is not None
        and reuse.whales.times_s.shape == samples.times_s.shape
        and np.array_equal(reuse.whales.times_s, samples.times_s)
    ):
        whales, clock = reuse.whales, reuse.clock
    elif what_if and reuse is not None and reuse.clock.times_s.size >= 2:
        whales, clock = what_if_whales(reuse, scenario, env, samples.times_s)
    elif samples.times_s.size >= 2:  # the tracks go on past the ETA, for what-ifs arriving later
        clock = whales_for_scenario(scenario, env, _clock_times(samples.times_s, float(samples.times_s[-1])))
        whales = clock.head(samples.times_s.size)
    else:
        whales = clock = whales_for_scenario(scenario, env, samples.times_s)
    base_exp = scenario_exposure(scenario, samples, whales, field)
    timings["baseline_s"] = time.perf_counter() - t
    check()

    report(0.05, "planning the route (BIT*)" if scenario.voyage.route == "free" else "fixed route")
    t = time.perf_counter()
    target = clock if objective_whales is None else objective_whales
    # the route's cost raster weighs the whales over the voyage only, not the clock's margin
    if route_whales is not None:
        route_target = route_whales
    else:
        route_target = whales if objective_whales is None else objective_whales
    if route is None:
        route = (
            reuse.route
            if what_if and reuse is not None
            else route_for_scenario(scenario, env, field, route_target)
        )
    timings["route_s"] = time.perf_counter() - t
    check()

    report(0.25, "building the speed tables")
    t = time.perf_counter()
    try:
        problem = speed_problem_for_scenario(
            scenario, env, field, route_xy_m=route.waypoints_xy_m, whales=target, substeps=SUBSTEPS,
            tables_from=_tables_source(route.waypoints_xy_m, samples.times_s), cancelled=cancelled,
            on_progress=lambda f: report(0.25 + 0.2 * f, f"building the speed tables: {100 * f:.0f} %"),
        )  # fmt: skip
    except SpeedTablesCancelled:
        raise PlanCancelled("replan cancelled") from None
    _remember(problem)
    timings["speed_tables_s"] = time.perf_counter() - t
    check()
    initial = reuse.speed.speeds_kn if what_if and reuse is not None else None

    method = optimizer or scenario.optimizer.speed_optimizer

    def speed_progress(p: GAProgress | MMIteration) -> None:
        if isinstance(p, GAProgress):
            report(0.45 + 0.5 * p.progress, f"GA generation {p.generation}: J_s {p.best_j_s_db:.2f} dB")
        else:
            report(0.45, f"DP pass {p.iteration}: J_s {p.j_s_db:.2f} dB")

    report(0.45, f"optimising speeds ({method.upper()})")
    t = time.perf_counter()
    speed = optimise_scenario_speeds(
        scenario, problem, method, progress_bar=progress, initial=initial,
        on_progress=speed_progress if on_progress is not None else None, cancelled=cancelled,
    )  # fmt: skip
    timings["speed_optimise_s"] = time.perf_counter() - t
    speed.info["tables_reused"] = problem.tables_reused
    speed.info["tables_interpolated"] = problem.tables_interpolated
    speed.info["route_kept"] = what_if
    check()

    report(0.95, "assessing the voyages")
    optimal = speed.voyage
    opt_samples = sample_voyage(optimal, SUBSTEPS)
    if not np.allclose(opt_samples.times_s, samples.times_s):
        raise RuntimeError("optimised and baseline voyages must share sample times (same ETA and legs)")
    opt_exp = scenario_exposure(scenario, opt_samples, whales, field)
    timings["total_s"] = sum(timings.values())
    report(1.0, "done")
    return Plan(
        scenario, baseline, base_exp, optimal, opt_exp, route, speed, whales, field.name, timings,
        whale_clock=clock if clock is not whales else None,
    )  # fmt: skip
