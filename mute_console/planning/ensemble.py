"""Whale-position uncertainty: a plan and its baseline over an ensemble of whale draws.

The M2 whales of a scenario are one draw from the SRKW density and motion
models (``whales.seed``). An *ensemble* is ``n`` draws of the same models with
whale seeds ``seed, seed + 1, ..., seed + n - 1`` (``seed`` defaults to the
scenario's own, so draw 0 is the scenario's whales and a 1-draw ensemble is the
single-draw answer). Each draw places the whales afresh from the density
(``kde`` source) and moves them with fresh random velocities; fixed whales keep
their positions and only their motion is redrawn (none for ``static``).

:func:`evaluate_ensemble` sails the plan's optimal and baseline voyages past
every draw with the planner's exposure model and reports J_s per draw, its
p10/p50/p90, and the share of draws in which the plan is quieter than the
baseline. :func:`plan_expected` plans for the expected J_s over the ensemble,
a robust plan: E_d[J_s] = mean over draws d and whales w of SEL_dw, which is
J_s over all draws' whales stacked, so the speed problem is the usual one with
``n x n_whale`` whales (its tables are one per whale and draw; the DP weights
and sums them per majorise-minimise pass, the GA evaluates it directly).

Units: times s from departure, SEL and J_s dB re 1 uPa^2 h.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from mute_console.errors import MuteError
from mute_console.planning.exposure import Exposure, sample_voyage
from mute_console.planning.route.raster import DEFAULT_MAX_TIMES
from mute_console.whales.motion import WhaleTracks

if TYPE_CHECKING:
    from mute_console.acoustics.tl_field import TransmissionLossField
    from mute_console.data.environment import Environment
    from mute_console.planning.plan import Plan
    from mute_console.scenario import Scenario

MAX_DRAWS = 1000
"""Most ensemble draws one request may ask for."""
PERCENTILES: tuple[float, float, float] = (10.0, 50.0, 90.0)
Objective = Literal["single", "expected"]


def draw_seeds(n: int, seed: int) -> list[int]:
    """Whale seeds of an ``n``-draw ensemble starting at ``seed``."""
    if not 1 <= int(n) <= MAX_DRAWS:
        raise MuteError(f"ensemble size must be 1-{MAX_DRAWS} draws, got {n}")
    return [int(seed) + k for k in range(int(n))]


def ensemble_tracks(
    scenario: Scenario, env: Environment, times_s: NDArray[np.float64], n: int, seed: int | None = None
) -> list[WhaleTracks]:
    """``n`` draws of ``scenario``'s whales at ``times_s`` (s); ``seed`` defaults to ``whales.seed``."""
    from mute_console.whales import whale_draws

    first = scenario.whales.seed if seed is None else int(seed)
    return whale_draws(scenario, env, times_s, draw_seeds(n, first))


def stack_tracks(draws: list[WhaleTracks]) -> WhaleTracks:
    """All draws' whales as one :class:`WhaleTracks` (draw-major: draw 0's whales first)."""
    if not draws:
        raise MuteError("an ensemble needs at least one draw")
    times = draws[0].times_s
    for d in draws[1:]:
        if d.times_s.shape != times.shape or not np.array_equal(d.times_s, times):
            raise MuteError("ensemble draws must share their sample times")
    return WhaleTracks(
        times_s=times,
        xy_m=np.concatenate([d.xy_m for d in draws], axis=0),
        depth_m=np.concatenate([d.depth_m for d in draws], axis=0),
        velocity_m_s=np.concatenate([d.velocity_m_s for d in draws], axis=0),
        motion=draws[0].motion,
        avoidance_events=np.concatenate([d.avoidance_events for d in draws]),
        info={"ensemble_draws": len(draws), "whales_per_draw": draws[0].n_whales},
    )


def route_sample(draws: list[WhaleTracks], max_times: int = DEFAULT_MAX_TIMES) -> WhaleTracks:
    """Whale positions for the route's cost raster: every draw, about ``max_times / n`` times each.

    The raster averages the received intensity over whales and times (at most ``max_times``
    per whale, :func:`~mute_console.planning.route.raster.exposure_cost_raster`), so one draw's
    whales at 24 times cost what ``n`` draws' whales at ``24 / n`` times cost. Draw ``k`` takes
    its times evenly spread with an offset of ``k / n`` of the spacing, so together the draws
    cover the voyage. The result's ``times_s`` are placeholders (the raster uses positions only).
    One draw is returned as it is.
    """
    n = len(draws)
    if n == 1:
        return draws[0]  # the raster picks its own times: the single-draw route
    nt = draws[0].n_times
    per = max(1, math.ceil(max_times / n))
    xy, z = [], []
    for k, d in enumerate(draws):
        frac = (np.arange(per) + (k + 0.5) / n) / per
        idx = np.clip(np.round(frac * (nt - 1)).astype(int), 0, nt - 1)
        xy.append(d.xy_m[:, idx])
        z.append(d.depth_m[:, idx])
    xy_all, z_all = np.concatenate(xy, axis=0), np.concatenate(z, axis=0)
    return WhaleTracks(
        times_s=np.arange(per, dtype=float),
        xy_m=xy_all,
        depth_m=z_all,
        velocity_m_s=np.zeros_like(xy_all),
        motion=draws[0].motion,
        avoidance_events=np.zeros(xy_all.shape[0], dtype=np.int64),
        info={"ensemble_draws": n, "times_per_whale": per, "positions_only": True},
    )


def _quantiles(values: NDArray[np.float64]) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    p = np.nanpercentile(v, PERCENTILES) if np.isfinite(v).any() else [math.nan] * 3
    mean = float(np.nanmean(v)) if np.isfinite(v).any() else math.nan
    return {"p10": float(p[0]), "p50": float(p[1]), "p90": float(p[2]), "mean": mean}


def cumulative_j_s_db(exposure: Exposure) -> NDArray[np.float64]:
    """Running J_s (mean over whales of the cumulative SEL, dB re 1 uPa^2 h) at every sample, (m,).

    NaN while a whale has received nothing yet (SEL -inf).
    """
    c = np.asarray(exposure.cumulative_sel_db, dtype=float)
    c = np.where(np.isfinite(c), c, np.nan)
    return np.mean(c, axis=0)


@dataclass(frozen=True)
class EnsembleResult:
    """A plan and its baseline over ``n`` whale draws (J_s in dB re 1 uPa^2 h)."""

    seeds: tuple[int, ...]
    """Whale seed of each draw."""
    baseline_j_s_db: NDArray[np.float64]
    """Baseline J_s per draw, (n,)."""
    optimal_j_s_db: NDArray[np.float64]
    """Plan J_s per draw, (n,)."""
    times_s: NDArray[np.float64]
    """Exposure sample times (s), (m,)."""
    baseline_cumulative_db: NDArray[np.float64]
    """Running J_s of the baseline per draw (dB re 1 uPa^2 h), (n, m)."""
    optimal_cumulative_db: NDArray[np.float64]
    """Running J_s of the plan per draw, (n, m)."""
    objective: Objective = "single"
    """What the plan minimised: the scenario's own draw, or the expected J_s over this ensemble."""
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.seeds)

    @property
    def delta_j_s_db(self) -> NDArray[np.float64]:
        """Plan minus baseline J_s per draw (dB), (n,); negative is quieter."""
        return self.optimal_j_s_db - self.baseline_j_s_db

    @property
    def p_plan_beats_baseline(self) -> float:
        """Share of draws in which the plan's J_s is below the baseline's."""
        return float(np.mean(self.delta_j_s_db < 0.0))

    def bands(self, which: Literal["baseline", "optimal"]) -> NDArray[np.float64]:
        """Running J_s p10, p50, p90 over draws at each sample (dB re 1 uPa^2 h), (3, m); NaN: unknown."""
        c = self.optimal_cumulative_db if which == "optimal" else self.baseline_cumulative_db
        out = np.full((3, c.shape[1]), np.nan)
        ok = np.isfinite(c).any(axis=0)
        if ok.any():
            out[:, ok] = np.nanpercentile(c[:, ok], PERCENTILES, axis=0)
        return out

    def summary(self) -> dict[str, Any]:
        """The ``ensemble`` section of ``mute plan --json`` and ``plan.json``."""
        return {
            "draws": self.n,
            "seeds": [self.seeds[0], self.seeds[-1]],
            "objective": self.objective,
            "baseline_j_s_db": _quantiles(self.baseline_j_s_db),
            "optimal_j_s_db": _quantiles(self.optimal_j_s_db),
            "delta_j_s_db": _quantiles(self.delta_j_s_db),
            "p_plan_beats_baseline": self.p_plan_beats_baseline,
            "per_draw": [
                {"seed": s, "baseline_j_s_db": float(b), "optimal_j_s_db": float(o)}
                for s, b, o in zip(self.seeds, self.baseline_j_s_db, self.optimal_j_s_db, strict=True)
            ],
            "timings_s": dict(self.timings_s),
        }


def evaluate_ensemble(
    plan: Plan,
    n: int,
    seed: int | None = None,
    *,
    env: Environment | None = None,
    field: TransmissionLossField | None = None,
    objective: Objective = "single",
    cancelled: Callable[[], bool] | None = None,
) -> EnsembleResult:
    """The plan's optimal and baseline voyages over ``n`` whale draws (see the module docstring).

    ``field`` defaults to the one named by the plan (``field_by_name(plan.field_name)``);
    ``cancelled()`` is checked between draws (raises :class:`~mute_console.planning.plan.PlanCancelled`).
    """
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.data.environment import load_environment
    from mute_console.planning.plan import SUBSTEPS, PlanCancelled, scenario_exposure

    t0 = time.perf_counter()
    scenario = plan.scenario
    env = env or load_environment()
    field = field or field_by_name(plan.field_name, scenario.environment.source_depth_m)
    base = sample_voyage(plan.baseline, SUBSTEPS)
    opt = sample_voyage(plan.optimal, SUBSTEPS)
    if not np.allclose(base.times_s, opt.times_s):
        raise MuteError("the plan's voyages do not share sample times; cannot evaluate an ensemble")
    first = scenario.whales.seed if seed is None else int(seed)
    seeds = draw_seeds(n, first)
    b_j, o_j, b_c, o_c = [], [], [], []
    t1 = time.perf_counter()
    draws = ensemble_tracks(scenario, env, base.times_s, n, first)
    t_tracks = time.perf_counter() - t1
    for whales in draws:
        if cancelled is not None and cancelled():
            raise PlanCancelled("ensemble cancelled")
        eb = scenario_exposure(scenario, base, whales, field)
        eo = scenario_exposure(scenario, opt, whales, field)
        b_j.append(eb.j_s_db)
        o_j.append(eo.j_s_db)
        b_c.append(cumulative_j_s_db(eb))
        o_c.append(cumulative_j_s_db(eo))
    total = time.perf_counter() - t0
    return EnsembleResult(
        seeds=tuple(seeds),
        baseline_j_s_db=np.asarray(b_j, float),
        optimal_j_s_db=np.asarray(o_j, float),
        times_s=np.asarray(base.times_s, float),
        baseline_cumulative_db=np.asarray(b_c, float),
        optimal_cumulative_db=np.asarray(o_c, float),
        objective=objective,
        timings_s={"whale_tracks_s": t_tracks, "exposure_s": total - t_tracks, "total_s": total},
    )


def plan_expected(
    scenario: Scenario,
    n: int,
    seed: int | None = None,
    *,
    env: Environment | None = None,
    field: TransmissionLossField | None = None,
    optimizer: Literal["ga", "dp"] | None = None,
    **kwargs: Any,
) -> Plan:
    """The plan minimising the expected J_s over ``n`` whale draws (route and speeds).

    The route's cost raster averages the exposure over every draw's whales (at
    fewer times per whale, :func:`route_sample`, so the raster costs about what one
    draw's does), and the speed problem's J_s is the mean SEL over every draw's whales. The plan's
    own exposures (``baseline_exposure``, ``optimal_exposure``) are of the
    scenario's whales (draw ``seed`` = the scenario's by default). ``kwargs`` go
    to :func:`~mute_console.planning.plan.plan_scenario`.
    """
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.data.environment import load_environment
    from mute_console.planning.baseline import baseline_voyage
    from mute_console.planning.plan import SUBSTEPS, plan_scenario

    t0 = time.perf_counter()
    env = env or load_environment()
    field = field or field_by_name("auto", scenario.environment.source_depth_m)
    samples = sample_voyage(baseline_voyage(scenario, env, kwargs.get("read_ais")), SUBSTEPS)
    draws = ensemble_tracks(scenario, env, samples.times_s, n, seed)
    stacked = stack_tracks(draws)
    build = time.perf_counter() - t0
    plan = plan_scenario(
        scenario, env, field, optimizer, objective_whales=stacked, route_whales=route_sample(draws), **kwargs
    )
    plan.speed.info["objective"] = f"expected J_s over {len(draws)} whale draws"
    plan.speed.info["ensemble_draws"] = len(draws)
    plan.timings_s["ensemble_tracks_s"] = build
    return plan
