"""The voyage figure set: route map coloured by speed, speed profile, received level, SEL per whale."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from numpy.typing import NDArray

from mute_console.data.environment import Environment
from mute_console.outputs import save_figure
from mute_console.planning.exposure import Exposure
from mute_console.voyage import Voyage
from mute_console.whales.ids import whale_id

_STYLES = ("-", "--", ":", "-.")


_NO_PATH_BELOW_DB = 0.0
"""Received levels below this (dB re 1 uPa) only come from a TL field's "no path" cap: gaps in the plot."""


def _land(ax: plt.Axes, env: Environment, bounds: tuple[float, float, float, float]) -> None:
    x0, x1, y0, y1 = bounds
    for poly in env.coastline.land_utm.geoms:
        bx0, by0, bx1, by1 = poly.bounds
        if bx1 < x0 or bx0 > x1 or by1 < y0 or by0 > y1:
            continue
        xs, ys = poly.exterior.xy
        ax.fill(np.asarray(xs) / 1000, np.asarray(ys) / 1000, color="#d9d3c4", lw=0.3, ec="#8a8170")
    corridor = env.corridor
    for ring in getattr(corridor, "geoms", [corridor]):
        xs, ys = ring.exterior.xy
        ax.plot(np.asarray(xs) / 1000, np.asarray(ys) / 1000, color="#6b8fb3", lw=0.6, alpha=0.8)


def plot_voyages(
    env: Environment,
    voyages: Sequence[Voyage],
    exposures: Sequence[Exposure],
    whale_xy_m: NDArray[np.float64],
    out: str | Path,
    title: str = "",
) -> Path:
    """Four panels: map (routes coloured by speed, whale tracks), speed vs time, SPL per whale, SEL bars."""
    fig = plt.figure(figsize=(13, 9))
    grid = fig.add_gridspec(3, 2, width_ratios=(1.15, 1.0))
    ax_map = fig.add_subplot(grid[:, 0])
    ax_speed = fig.add_subplot(grid[0, 1])
    ax_spl = fig.add_subplot(grid[1, 1], sharex=ax_speed)
    ax_sel = fig.add_subplot(grid[2, 1])

    all_xy = np.vstack([v.xy_m for v in voyages] + [whale_xy_m.reshape(-1, 2)])
    pad = 8000.0
    bounds = (
        all_xy[:, 0].min() - pad,
        all_xy[:, 0].max() + pad,
        all_xy[:, 1].min() - pad,
        all_xy[:, 1].max() + pad,
    )
    _land(ax_map, env, bounds)
    vmin = min(float(v.speeds_kn.min()) for v in voyages)
    vmax = max(float(v.speeds_kn.max()) for v in voyages)
    norm = plt.Normalize(vmin, vmax if vmax > vmin else vmin + 1)
    for k, v in enumerate(voyages):
        seg = np.stack([v.xy_m[:-1], v.xy_m[1:]], axis=1) / 1000
        lc = LineCollection(list(seg), cmap="viridis", norm=norm, linewidths=3 - k, linestyles=_STYLES[k % 4])
        lc.set_array(v.speeds_kn)
        ax_map.add_collection(lc)
        ax_speed.step(v.times_s[:-1] / 3600, v.speeds_kn, where="post", ls=_STYLES[k % 4], label=v.label)
    fig.colorbar(lc, ax=ax_map, shrink=0.6, label="speed (kn)")
    for w in range(whale_xy_m.shape[0]):
        track = whale_xy_m[w] / 1000
        ax_map.plot(track[:, 0], track[:, 1], color="#c0392b", lw=1)
        ax_map.plot(*track[0], "o", color="#c0392b", ms=5)
        ax_map.annotate(
            whale_id(w), track[0], fontsize=8, color="#c0392b", xytext=(3, 3), textcoords="offset points"
        )
    ax_map.set_xlim(bounds[0] / 1000, bounds[1] / 1000)
    ax_map.set_ylim(bounds[2] / 1000, bounds[3] / 1000)
    ax_map.set_aspect("equal")
    ax_map.set_xlabel("UTM 10N easting (km)")
    ax_map.set_ylabel("northing (km)")
    ax_map.set_title("route, coloured by speed; whales in red")
    ax_speed.set_ylabel("speed (kn)")
    ax_speed.legend(fontsize=8)
    ax_speed.grid(alpha=0.3)

    n_whale = exposures[0].received_db.shape[0]
    colours = plt.cm.tab10(np.arange(n_whale) % 10)
    silent = False
    for k, (v, e) in enumerate(zip(voyages, exposures, strict=True)):
        for w in range(n_whale):
            level = np.asarray(e.received_db[w], float)
            gap = level < _NO_PATH_BELOW_DB  # the field's "no path" cap (island shadow): drawn as a gap
            silent |= bool(gap.any())
            ax_spl.plot(e.times_s / 3600, np.where(gap, np.nan, level), ls=_STYLES[k % 4], color=colours[w],
                        lw=1, label=f"{whale_id(w)} {v.label}" if n_whale <= 3 else None)  # fmt: skip
    if silent:
        ax_spl.set_title("gaps: no propagation path (the whale is in an island's shadow)", fontsize=8)
    ax_spl.set_xlabel("time since departure (h)")
    ax_spl.set_ylabel("SPL (dB re 1 uPa)")
    ax_spl.grid(alpha=0.3)
    if n_whale <= 3:
        ax_spl.legend(fontsize=7)

    width = 0.8 / len(exposures)
    idx = np.arange(n_whale)
    for k, (v, e) in enumerate(zip(voyages, exposures, strict=True)):
        ax_sel.bar(idx + k * width, e.sel_db, width, label=f"{v.label}: J_s {e.j_s_db:.2f} dB")
    ax_sel.set_xticks(idx + width * (len(exposures) - 1) / 2, [whale_id(int(w)) for w in idx])
    ax_sel.set_ylabel("SEL (dB re 1 uPa² h)")
    lo = min(float(e.sel_db.min()) for e in exposures)
    hi = max(float(e.sel_db.max()) for e in exposures)
    ax_sel.set_ylim(lo - 5, hi + 3)
    ax_sel.legend(fontsize=8)
    ax_sel.grid(alpha=0.3, axis="y")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out, dpi=110)
