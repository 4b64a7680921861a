"""What the results panel plots: speed profiles, received levels, cumulative SEL and the J_s table.

Built from a :class:`~mute_console.planning.plan.Plan` (both voyages, the
followed one's levels) or from a recording (the recorded voyage, its logged
levels and SEL, the J_s its first plan predicted). Times in h from
departure, speeds in kn, levels dB re 1 uPa, SEL and J_s dB re 1 uPa^2 h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics import metrics
from mute_console.console.levels import heard, level_text
from mute_console.planning.ensemble import EnsembleResult
from mute_console.planning.plan import Plan
from mute_console.sim.replay import Recording
from mute_console.whales.ids import whale_ids

Which = Literal["optimal", "baseline"]


PROPAGATION_WORDS: dict[str, str] = {
    "bellhop-gridded": "Bellhop TL table",
    "bellhop": "Bellhop",
    "analytic": "spreading + absorption",
    "pelagic": "pelagic model",
}
"""Plain names of the TL fields for titles."""


def propagation_words(name: str | None) -> str:
    return PROPAGATION_WORDS.get(name or "", name or "unknown propagation")


@dataclass(frozen=True)
class JsRow:
    """One line of the J_s table (dB re 1 uPa^2 h); NaN (or a "no path" level) when unknown.

    ``baseline_db`` is the reference column (the plan's baseline, or a recording's planned
    prediction), ``optimal_db`` the compared one (the optimal plan, or what was recorded).
    """

    name: str
    baseline_db: float
    optimal_db: float

    @property
    def delta_db(self) -> float:
        if not (heard(self.baseline_db) and heard(self.optimal_db)):
            return math.nan
        return self.optimal_db - self.baseline_db


@dataclass(frozen=True)
class ResultSeries:
    """Everything the results panel shows for one voyage source."""

    title: str
    speed_t_h: NDArray[np.float64]
    """Times of the speed samples (h), (k,)."""
    speed_kn: dict[str, NDArray[np.float64]]
    """Speed per voyage name (``baseline``, ``optimal`` or ``recorded``), each (k,)."""
    t_h: NDArray[np.float64]
    """Times of the level samples (h), (m,)."""
    whale_ids: tuple[str, ...]
    received_db: NDArray[np.float64]
    """Broadband received level of the followed voyage (dB re 1 uPa), (n_whale, m)."""
    cumulative_sel_db: NDArray[np.float64]
    """Cumulative SEL of the followed voyage (dB re 1 uPa^2 h), (n_whale, m)."""
    table: list[JsRow] = field(default_factory=list)
    """J_s first, then one row per whale."""
    followed: str = "optimal"
    columns: tuple[str, str] = ("baseline", "optimal")
    """Names of the table's two columns (a recording: ``planned baseline``, ``recorded``)."""
    sel_bands: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    """Whale-position uncertainty: running J_s p10, p50, p90 over an ensemble of whale draws per
    voyage (``baseline``, ``optimal``), each (3, m) at ``t_h`` (dB re 1 uPa^2 h); empty without one."""
    ensemble_line: str = ""
    """One line under the J_s table summarising the ensemble (empty without one)."""

    @property
    def j_s(self) -> JsRow | None:
        return self.table[0] if self.table else None

    def table_markdown(self) -> str:
        """The J_s table as markdown (dB re 1 uPa^2 h); "-" for no path or unknown."""

        def fmt(v: float, sign: bool = False) -> str:
            if sign:
                return f"{v:+.2f}" if math.isfinite(v) else "-"
            return level_text(v, 2)

        a, b = self.columns
        lines = [f"| dB re 1 uPa² h | {a} | {b} | Δ |", "|---|---:|---:|---:|"]
        for row in self.table:
            name = f"**{row.name}** (mean SEL)" if row.name == "J_s" else f"{row.name} SEL"
            lines.append(
                f"| {name} | {fmt(row.baseline_db)} | {fmt(row.optimal_db)} | {fmt(row.delta_db, True)} |"
            )
        if self.ensemble_line:
            lines += ["", self.ensemble_line]
        return "\n".join(lines)


def _leg_steps(times_s: NDArray[np.float64], speeds: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Step-shaped (t h, speed kn) for legs: each leg's speed at its start and end time."""
    t = np.repeat(times_s / 3600.0, 2)[1:-1]
    v = np.repeat(speeds, 2)
    return t, v


def ensemble_words(ensemble: EnsembleResult) -> str:
    """The J_s spread over an ensemble of whale draws in one line (dB re 1 uPa^2 h)."""
    s = ensemble.summary()
    o, b = s["optimal_j_s_db"], s["baseline_j_s_db"]
    return (
        f"*Whale positions uncertain*: over {ensemble.n} draws of the whales, J_s p10-p90 is "
        f"{o['p10']:.1f}-{o['p90']:.1f} dB for the plan and {b['p10']:.1f}-{b['p90']:.1f} dB for the "
        f"baseline; the plan is quieter in {100 * ensemble.p_plan_beats_baseline:.0f} % of draws "
        "(bands on the SEL chart)."
    )


def series_from_plan(
    plan: Plan, which: Which = "optimal", ensemble: EnsembleResult | None = None
) -> ResultSeries:
    """The results of a plan; the level plots follow the ``which`` voyage; ``ensemble`` adds the bands."""
    b, o = plan.baseline, plan.optimal
    tb, vb = _leg_steps(b.times_s, b.speeds_kn)
    to, vo = _leg_steps(o.times_s, o.speeds_kn)
    if tb.shape != to.shape or not np.allclose(tb, to):
        vo = np.interp(tb, to, vo)
    exposure = plan.optimal_exposure if which == "optimal" else plan.baseline_exposure
    ids = whale_ids(exposure.sel_db.size)
    rows = [JsRow("J_s", plan.baseline_exposure.j_s_db, plan.optimal_exposure.j_s_db)]
    rows += [
        JsRow(w, float(sb), float(so))
        for w, sb, so in zip(ids, plan.baseline_exposure.sel_db, plan.optimal_exposure.sel_db, strict=True)
    ]
    bands: dict[str, NDArray[np.float64]] = {}
    line = ""
    if ensemble is not None and ensemble.times_s.shape == exposure.times_s.shape:
        bands = {"baseline": ensemble.bands("baseline"), "optimal": ensemble.bands("optimal")}
        line = ensemble_words(ensemble)
    route = "fixed route (the lane)" if plan.route.planner == "fixed" else "quiet route"
    method = "exact DP" if plan.speed.method == "dp" else "genetic algorithm"
    return ResultSeries(
        title=(
            f"**{plan.scenario.name}**: {route}, speeds by {method}; "
            f"sound from {propagation_words(plan.field_name)}; Δ is against this plan's own baseline "
            f"(the lane at the same ETA)"
        ),
        speed_t_h=tb,
        speed_kn={"baseline": vb, "optimal": vo},
        t_h=exposure.times_s / 3600.0,
        whale_ids=ids,
        received_db=exposure.received_db,
        cumulative_sel_db=exposure.cumulative_sel_db,
        table=rows,
        followed=which,
        sel_bands=bands,
        ensemble_line=line,
    )


def series_from_recording(rec: Recording) -> ResultSeries:
    """The results of a recording: the recorded voyage, logged levels, SEL; J_s vs the plan's prediction."""
    order = np.argsort(rec.ship_times_s, kind="stable")
    logged = rec.final_sel_db
    planned = _planned(rec)
    rows = [JsRow("J_s", planned.get("baseline_j_s", math.nan), float(metrics.mean_sel_db(logged)))]
    for w, wid in enumerate(rec.whale_ids):
        rows.append(JsRow(wid, planned.get(f"baseline_{wid}", math.nan), float(logged[w])))
    return ResultSeries(
        title=(
            f"**recording {Path(rec.path).name}**: what was sailed and heard, against what its first "
            f"plan predicted for the baseline; sound from {propagation_words(rec.propagation)}"
        ),
        speed_t_h=rec.ship_times_s[order] / 3600.0,
        speed_kn={"recorded": rec.ship_speed_kn[order]},
        t_h=rec.times_s / 3600.0,
        whale_ids=rec.whale_ids,
        received_db=rec.received_db,
        cumulative_sel_db=rec.cumulative_sel_db,
        table=rows,
        followed="recorded",
        columns=("planned baseline", "recorded"),
    )


def _planned(rec: Recording) -> dict[str, float]:
    """Baseline J_s and per-whale SEL of the recording's first plan (the reference for the table)."""
    if not rec.plan_summaries:
        return {}
    summary = rec.plan_summaries[0].get("summary", {})
    out: dict[str, float] = {}
    base = summary.get("baseline", {})
    if isinstance(base.get("j_s_db"), int | float):
        out["baseline_j_s"] = float(base["j_s_db"])
    for wid, sides in (summary.get("per_whale_sel_db") or {}).items():
        if isinstance(sides, dict) and isinstance(sides.get("baseline"), int | float):
            out[f"baseline_{wid}"] = float(sides["baseline"])
    return out
