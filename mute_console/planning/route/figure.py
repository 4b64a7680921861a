"""Route figure: exposure density raster, allowed corridor, planned route, centreline and whales."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from numpy.typing import ArrayLike
from shapely.geometry.base import BaseGeometry

from mute_console.outputs import save_figure
from mute_console.planning.route.bitstar import RoutePlan
from mute_console.planning.route.raster import CostRaster


def _rings(geom: BaseGeometry) -> list[np.ndarray]:
    out = []
    for poly in getattr(geom, "geoms", [geom]):
        out.append(np.asarray(poly.exterior.coords))
        out.extend(np.asarray(r.coords) for r in poly.interiors)
    return out


def plot_route(
    out: str | Path,
    raster: CostRaster,
    plans: Sequence[RoutePlan],
    corridor: BaseGeometry | None = None,
    centreline_xy_m: ArrayLike | None = None,
    whale_xy_m: ArrayLike | None = None,
    land: BaseGeometry | None = None,
    title: str = "",
    pad_m: float = 8000.0,
) -> Path:
    """Map (km, UTM) of log10 r with the routes in ``plans``, the corridor, centreline and whale tracks."""
    pts = [p.waypoints_xy_m for p in plans]
    if centreline_xy_m is not None:
        pts.append(np.asarray(centreline_xy_m, dtype=float))
    allxy = np.vstack(pts)
    x0, y0 = allxy.min(axis=0) - pad_m
    x1, y1 = allxy.max(axis=0) + pad_m
    fig, ax = plt.subplots(figsize=(10, 8))
    v = raster.values if raster.computed is None else np.where(raster.computed, raster.values, np.nan)
    pos = v[v > 0]
    norm = (
        LogNorm(vmin=max(float(pos.min()), float(pos.max()) * 1e-4), vmax=float(pos.max()))
        if pos.size
        else None
    )
    h = raster.cell_m / 2
    extent = (
        (raster.x[0] - h) / 1e3,
        (raster.x[-1] + h) / 1e3,
        (raster.y[0] - h) / 1e3,
        (raster.y[-1] + h) / 1e3,
    )
    im = ax.imshow(
        np.where(v > 0, v, np.nan), origin="lower", extent=extent, cmap="magma_r", norm=norm, alpha=0.85
    )
    fig.colorbar(
        im, ax=ax, shrink=0.7, label=f"exposure density r (re {raster.info.get('reference_db', '?')} dB)"
    )
    if land is not None:
        for ring in _rings(land):
            bx0, by0 = ring.min(axis=0)
            bx1, by1 = ring.max(axis=0)
            if bx1 < x0 or bx0 > x1 or by1 < y0 or by0 > y1:
                continue
            ax.fill(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color="#d9d3c4", ec="#8a8170", lw=0.3)
    if corridor is not None:
        for ring in _rings(corridor):
            ax.plot(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color="#2c6da3", lw=0.7)
    if centreline_xy_m is not None:
        c = np.asarray(centreline_xy_m, dtype=float) / 1e3
        ax.plot(c[:, 0], c[:, 1], "--", color="#444444", lw=1.2, label="lane centreline")
    for k, p in enumerate(plans):
        w = p.waypoints_xy_m / 1e3
        ax.plot(
            w[:, 0],
            w[:, 1],
            "-o",
            ms=2.5,
            lw=2.0 - 0.4 * k,
            label=f"{p.planner}: {p.length_nm:.1f} NM, J {p.cost / 1e3:.1f} km",
        )
    if whale_xy_m is not None:
        wxy = np.asarray(whale_xy_m, dtype=float) / 1e3
        for i in range(wxy.shape[0]):
            ax.plot(wxy[i, :, 0], wxy[i, :, 1], color="#1a9850", lw=1)
            ax.plot(*wxy[i, 0], "^", color="#1a9850", ms=6)
    ax.set_xlim(x0 / 1e3, x1 / 1e3)
    ax.set_ylim(y0 / 1e3, y1 / 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("easting (km, UTM 10N)")
    ax.set_ylabel("northing (km, UTM 10N)")
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return save_figure(fig, out, dpi=130)
