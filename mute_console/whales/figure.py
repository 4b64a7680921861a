"""The whale-model figure: KDE placement density with sightings and sampled tracks, CV curve, depth model."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from mute_console.data.environment import Environment
from mute_console.data.geo import utm_to_lonlat
from mute_console.data.mapfig import frame_lonlat
from mute_console.outputs import save_figure
from mute_console.whales.density import LN_M2_PER_KM2, WhaleDensity
from mute_console.whales.depth import SRKW_DEPTH, DepthModel
from mute_console.whales.habitat import Habitat
from mute_console.whales.motion import WhaleTracks

log = logging.getLogger(__name__)


def water_density_grid(
    density: WhaleDensity, habitat: Habitat, step_cells: int = 2
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Placement density (per km^2) on every ``step_cells``-th grid cell: the KDE truncated to valid water.

    Returns cell-centre x, y (UTM m) and the density, each (ny, nx); NaN where whales cannot be.
    """
    g = habitat.grid
    X, Y = np.meshgrid(g.x[::step_cells], g.y[::step_cells])
    ok = habitat.valid_points(X, Y)
    dens = np.full(X.shape, np.nan)
    dens[ok] = np.exp(density.log_density_xy(X[ok], Y[ok]))
    cell_km2 = (g.spacing_m * step_cells / 1000.0) ** 2
    dens /= np.nansum(dens) * cell_km2
    return X, Y, dens


def _hdr_levels(dens: NDArray[np.float64], fractions: tuple[float, ...]) -> list[float]:
    """Density thresholds enclosing ``fractions`` of the probability (highest-density regions)."""
    v = np.sort(dens[np.isfinite(dens)])[::-1]
    cum = np.cumsum(v) / v.sum()
    return [float(v[min(int(np.searchsorted(cum, f)), v.size - 1)]) for f in fractions]


def render_whale_map(
    env: Environment,
    density: WhaleDensity,
    habitat: Habitat,
    tracks: WhaleTracks | None,
    out: Path,
    *,
    depth_model: DepthModel = SRKW_DEPTH,
    max_depth_m: float = 100.0,
    step_cells: int = 2,
    dpi: int = 150,
) -> Path:
    """Draw the figure to ``out`` (PNG) and return the path."""
    import cmocean
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D

    X, Y, dens = water_density_grid(density, habitat, step_cells)
    lon, lat = utm_to_lonlat(X, Y)
    sg = env.sightings
    show_lon, show_lat = [sg.lon], [sg.lat]
    if tracks is not None:
        tlat, tlon = tracks.latlon()
        show_lon.append(tlon.ravel())
        show_lat.append(tlat.ravel())
    all_lon, all_lat = np.concatenate(show_lon), np.concatenate(show_lat)
    margin = 0.08  # deg
    lon0, lon1 = float(all_lon.min()) - margin, float(all_lon.max()) + margin
    lat0, lat1 = float(all_lat.min()) - margin / 1.5, float(all_lat.max()) + margin / 1.5

    fig = plt.figure(figsize=(16, 8.4))
    gs = fig.add_gridspec(2, 2, width_ratios=[2.9, 1.0], height_ratios=[1.0, 1.3], wspace=0.12, hspace=0.32)
    ax = fig.add_subplot(gs[:, 0])
    ax_cv = fig.add_subplot(gs[0, 1])
    ax_d = fig.add_subplot(gs[1, 1])

    # ---- map: water-truncated placement density
    ax.set_facecolor("#f4f8fb")
    vmax = float(np.nanmax(dens))
    cmap = cmocean.cm.amp.with_extremes(under="#f4f8fb")
    mesh = ax.pcolormesh(
        lon,
        lat,
        np.ma.masked_invalid(dens),
        cmap=cmap,
        norm=LogNorm(vmin=vmax / 300.0, vmax=vmax),
        shading="nearest",
        rasterized=True,
    )
    levels = _hdr_levels(dens, (0.9, 0.5))
    ax.contour(
        lon,
        lat,
        np.nan_to_num(dens, nan=0.0),
        levels=levels,
        colors=["#5b2a86", "#5b2a86"],
        linewidths=[0.8, 1.4],
        linestyles=["--", "-"],
    )
    ax.add_collection(
        PolyCollection(
            [np.asarray(p.exterior.coords) for p in env.coastline.land_ll.geoms],
            facecolors="#e3dccd",
            edgecolors="#8a7f6d",
            linewidths=0.3,
            zorder=3,
        ),
        autolim=False,
    )
    clat, clon = env.centreline.to_latlon()
    ax.plot(clon, clat, color="#4d4d4d", lw=1.0, ls=(0, (5, 3)), zorder=4)
    ax.scatter(sg.lon, sg.lat, s=5, c="black", edgecolors="none", alpha=0.55, zorder=5)
    handles = [
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=3,
            color="black",
            alpha=0.6,
            label=f"SRKW encounter positions (CWR 2017-24), n = {sg.n_points}",
        ),
        Line2D([], [], color="#5b2a86", lw=1.4, label="50 % of placement probability"),
        Line2D([], [], color="#5b2a86", lw=0.8, ls="--", label="90 % of placement probability"),
        Line2D([], [], color="#4d4d4d", lw=1.0, ls=(0, (5, 3)), label="outbound lane centreline"),
    ]
    if tracks is not None:
        colours = cmocean.cm.phase(np.linspace(0.05, 0.95, tracks.n_whales))
        for w in range(tracks.n_whales):
            ax.plot(tlon[w], tlat[w], color="white", lw=2.6, zorder=6, solid_capstyle="round")
            ax.plot(tlon[w], tlat[w], color=colours[w], lw=1.5, zorder=7, solid_capstyle="round")
            ax.scatter(tlon[w, 0], tlat[w, 0], s=40, c=[colours[w]], edgecolors="black", lw=0.7, zorder=8)
            ax.scatter(
                tlon[w, -1],
                tlat[w, -1],
                s=40,
                marker="s",
                c="white",
                edgecolors=[colours[w]],
                lw=1.4,
                zorder=8,
            )
        hours = (tracks.times_s[-1] - tracks.times_s[0]) / 3600.0
        handles += [
            Line2D(
                [],
                [],
                color=colours[0],
                lw=1.5,
                label=f"{tracks.n_whales} sampled whales, {tracks.motion} motion, {hours:g} h",
            ),
            Line2D([], [], ls="", marker="o", ms=6, mfc="#999999", mec="black", label="start"),
            Line2D([], [], ls="", marker="s", ms=6, mfc="white", mec="#555555", label="end"),
        ]
    frame_lonlat(ax, (lon0, lon1), (lat0, lat1))
    ax.set_title(
        f"SRKW placement density: Gaussian KDE of {sg.n_points} sighting positions, "
        f"bandwidth {density.bandwidth_m / 1000:.2f} km by grouped {density.n_folds}-fold CV;\n"
        f"truncated to water at least {habitat.min_seabed_m:g} m deep (whales are placed only there)",
        fontsize=10,
    )
    ax.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=8, frameon=False
    )
    cb = fig.colorbar(mesh, ax=ax, shrink=0.7, pad=0.012, extend="min")
    cb.set_label("whale placement probability density (per km²)")

    # ---- CV curve
    bw_km = density.bandwidths_m / 1000.0
    score = density.cv_scores + LN_M2_PER_KM2
    ax_cv.plot(bw_km, score, "o-", color="#5b2a86", ms=3.5, lw=1.2)
    ax_cv.axvline(density.bandwidth_m / 1000.0, color="#c0392b", lw=1.0, ls="--")
    ax_cv.annotate(
        f"chosen {density.bandwidth_m / 1000:.2f} km\nscore {density.cv_score + LN_M2_PER_KM2:.3f}",
        (density.bandwidth_m / 1000.0, float(score.min())),
        xytext=(6, 8),
        textcoords="offset points",
        fontsize=8,
        color="#c0392b",
    )
    ax_cv.set_xscale("log")
    ax_cv.set_xlabel("KDE bandwidth (km)")
    ax_cv.set_ylabel("held-out mean log-density\n(ln per km²)")
    ax_cv.set_title("bandwidth by cross-validation (folds grouped by encounter)", fontsize=9)
    ax_cv.grid(alpha=0.3, which="both")

    # ---- depth model: depths of whales actually placed (KDE position, seabed and TL-range clips)
    from mute_console.whales.placement import sample_whales

    placed = sample_whales(
        env, 5000, seed=0, density=density, depth_model=depth_model, max_depth_m=max_depth_m, habitat=habitat
    ).depth_m
    bin_m = 2.5
    edges = np.arange(0.0, max_depth_m + bin_m, bin_m)
    hist, _ = np.histogram(placed, bins=edges)
    ax_d.barh(
        edges[:-1],
        100.0 * hist / hist.sum(),
        height=bin_m,
        align="edge",
        color="#7fb3d5",
        ec="#2e6f95",
        lw=0.4,
        label=f"{placed.size} placed whales (seabed and {max_depth_m:g} m clips)",
    )
    z = np.linspace(0.0, max_depth_m, 400)
    ax_d.plot(
        100.0 * bin_m * depth_model.pdf(z), z, color="#1b4f72", lw=1.3, label="depth mixture before clipping"
    )
    ax_d.axhline(20.0, color="#c0392b", lw=1.0, ls="--")
    yx = ax_d.get_yaxis_transform()
    top = float((placed <= 20.0).mean())
    ax_d.text(
        0.97,
        17.0,
        f"{100 * top:.0f} % in the top 20 m\n(Baird et al.: > 70 %)",
        transform=yx,
        ha="right",
        fontsize=8,
        color="#c0392b",
    )
    deep = depth_model.fraction_deeper(max_depth_m)
    ax_d.text(
        0.97,
        max_depth_m - 4.0,
        f"{100 * deep:.1f} % would dive past {max_depth_m:g} m\n(max 201 m): clipped",
        transform=yx,
        ha="right",
        fontsize=8,
        color="#1b4f72",
    )
    ax_d.set_ylim(max_depth_m + 2, 0)
    ax_d.set_xlabel(f"share of whales per {bin_m:g} m (%)")
    ax_d.set_ylabel("depth (m)")
    ax_d.set_title("depth model: 75 % in 1-20 m, exponential tail to 201 m", fontsize=9)
    ax_d.legend(loc="center right", fontsize=7.5)
    ax_d.grid(alpha=0.3)

    return save_figure(fig, out, "whale map", dpi=dpi, bbox_inches="tight")
