"""The ETA trade-off figure: optimal and baseline J_s, and the fuel estimate, against the ETA."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from mute_console.planning.tradeoff import Tradeoff


def plot_tradeoff(t: Tradeoff, out: str | Path) -> Path:
    """Two panels on one ETA axis (h): J_s (dB re 1 uPa^2 h) and fuel (t); scenario ETA and knee marked."""
    ok = sorted(t.feasible(), key=lambda p: p.eta_h)
    bad = [p for p in t.points if not p.feasible]
    fig, (ax_j, ax_f) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True)
    x = [p.eta_h for p in ok]
    nan = float("nan")  # no baseline at an ETA it cannot make: a gap in its line
    ax_j.plot(x, [p.j_s_db for p in ok], "o-", color="#d6336c", ms=4, label="optimal (exact DP)")
    base_j = [nan if p.baseline_j_s_db is None else p.baseline_j_s_db for p in ok]
    base_f = [nan if p.baseline_fuel_t is None else p.baseline_fuel_t for p in ok]
    ax_j.plot(x, base_j, "s--", color="#495057", ms=3, label="baseline")
    no_base = [p for p in ok if not p.baseline_feasible]
    if no_base:
        ax_j.plot(
            [p.eta_h for p in no_base], [p.j_s_db for p in no_base], "o", mfc="none", mec="#495057", ms=10,
            label="baseline infeasible (optimum shown)",
        )  # fmt: skip
    ax_f.plot(x, [p.fuel_t for p in ok], "o-", color="#d6336c", ms=4, label="optimal")
    ax_f.plot(x, base_f, "s--", color="#495057", ms=3, label="baseline")
    for ax in (ax_j, ax_f):
        ax.axvline(
            t.scenario_eta_h, color="#1c7ed6", lw=1.2, ls=":", label=f"scenario ETA {t.scenario_eta_h:g} h"
        )
        ax.grid(alpha=0.3)
    if t.knee is not None and t.knee.j_s_db is not None:
        k = t.knee
        ax_j.plot([k.eta_h], [k.j_s_db], "D", color="#f59f00", ms=9, zorder=5, label="knee")
        ax_j.annotate(
            f"knee: ETA {k.eta_h:g} h\nJ_s {k.j_s_db:.1f} dB, {k.mean_speed_kn:.1f} kn mean",
            (k.eta_h, k.j_s_db), xytext=(12, 18), textcoords="offset points", fontsize=9,
            arrowprops={"arrowstyle": "-", "color": "#f59f00"},
        )  # fmt: skip
    if bad:
        y0 = min((p.j_s_db for p in ok if p.j_s_db is not None), default=0.0)
        ax_j.plot([p.eta_h for p in bad], [y0] * len(bad), "x", color="#868e96", label="infeasible ETA")
    ax_j.set_ylabel("J_s (dB re 1 µPa² h)")
    ax_f.set_ylabel("fuel, estimate (t)")
    ax_f.set_xlabel("ETA (h after departure)")
    ax_j.legend(fontsize=8, loc="best")
    ax_f.legend(fontsize=8, loc="best")
    ax_j.set_title(
        f"{t.scenario}: what a quieter voyage costs ({t.route_nm:.1f} NM, propagation {t.propagation})",
        fontsize=10,
    )
    ax_f.text(
        0.01, 0.02, "fuel: admiralty-coefficient estimate with class defaults; CO2 = 3.114 x fuel",
        transform=ax_f.transAxes, fontsize=7, color="#495057",
    )  # fmt: skip
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)
