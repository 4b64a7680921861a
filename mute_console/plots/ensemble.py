"""The ensemble figure: running J_s of the plan and the baseline over whale draws, and the per-draw ΔJ_s."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mute_console.planning.ensemble import EnsembleResult

COLOURS = {"baseline": "#495057", "optimal": "#d6336c"}


def plot_ensemble(result: EnsembleResult, out: str | Path, title: str = "") -> Path:
    """Left: running J_s (dB re 1 uPa^2 h) p10-p90 bands and p50 against time (h); right: ΔJ_s per draw."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, (ax, ax_d) = plt.subplots(1, 2, figsize=(12, 4.6), width_ratios=(1.7, 1.0))
    t_h = result.times_s / 3600.0
    for which, words in (("baseline", "baseline"), ("optimal", "plan")):
        lo, mid, hi = result.bands(which)  # type: ignore[arg-type]
        c = COLOURS[which]
        ax.fill_between(t_h, lo, hi, color=c, alpha=0.22, lw=0, label=f"{words}: p10-p90")
        ax.plot(t_h, mid, color=c, lw=1.8, label=f"{words}: p50")
    ax.set_xlabel("time since departure (h)")
    ax.set_ylabel("running J_s (dB re 1 µPa² h)")
    finite = np.concatenate([result.bands("baseline").ravel(), result.bands("optimal").ravel()])
    finite = finite[np.isfinite(finite)]
    if finite.size:
        top = float(finite.max())
        ax.set_ylim(max(float(np.percentile(finite, 5)), top - 60.0) - 2.0, top + 3.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"mean SEL of the whales so far, {result.n} whale draws", fontsize=10)

    d = result.delta_j_s_db
    bins = max(5, min(30, result.n // 2))
    ax_d.hist(d[np.isfinite(d)], bins=bins, color=COLOURS["optimal"], alpha=0.75)
    ax_d.axvline(0.0, color="k", lw=0.8)
    for p, v in zip(("p10", "p50", "p90"), np.nanpercentile(d, (10, 50, 90)), strict=True):
        ax_d.axvline(v, color="#343a40", lw=0.8, ls="--")
        ax_d.text(v, ax_d.get_ylim()[1] * 0.95, f" {p}\n {v:+.1f}", fontsize=7, va="top")
    ax_d.set_xlabel("ΔJ_s plan − baseline (dB)")
    ax_d.set_ylabel("draws")
    ax_d.set_title(f"plan quieter in {100 * result.p_plan_beats_baseline:.0f} % of draws", fontsize=10)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
