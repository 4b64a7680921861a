"""The overview map: bathymetry, land, lane corridor and centreline, SRKW sightings, scenario endpoints."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mute_console.data.coastline import utm_geometry_to_ll
from mute_console.data.environment import PAPER_WHALE_M1, Environment
from mute_console.data.geo import METRES_PER_NM
from mute_console.errors import MuteError
from mute_console.outputs import save_figure

if TYPE_CHECKING:
    from shapely.geometry import Polygon
    from shapely.geometry.base import BaseGeometry

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MapPoint:
    """A labelled position (deg N, deg E) to draw on the map."""

    lat: float
    lon: float
    label: str
    kind: str  # "departure", "destination" or "whale"


def scenario_endpoints(folder: Path | None = None) -> list[MapPoint]:
    """Departure and destination of every scenario in ``folder`` (default ``scenarios/``), deduplicated.

    Scenarios that fail to load are skipped with a warning; if the scenario
    module is unavailable the list is empty.
    """
    try:
        from mute_console.scenario import list_scenarios, load_scenario
    except ImportError as exc:  # pragma: no cover - depends on the rest of the project
        log.warning("scenario endpoints not drawn: %s", exc)
        return []
    seen: dict[tuple[str, float, float], list[str]] = {}
    for path in list_scenarios(folder):
        try:
            sc = load_scenario(path)
        except MuteError as exc:
            log.warning("skipping scenario %s: %s", path.name, str(exc).splitlines()[0])
            continue
        for kind, p in (("departure", sc.voyage.departure), ("destination", sc.voyage.destination)):
            k = (kind, round(float(p.lat), 5), round(float(p.lon), 5))
            seen.setdefault(k, []).append(sc.name)
    return [
        MapPoint(
            lat,
            lon,
            f"{kind} ({', '.join(names)})" if len(names) < 3 else f"{kind} ({len(names)} scenarios)",
            kind,
        )
        for (kind, lat, lon), names in seen.items()
    ]


def frame_lonlat(
    ax: Any, lon: tuple[float, float], lat: tuple[float, float], aspect_lat: float | None = None
) -> None:
    """Show ``lon`` x ``lat`` (deg E, deg N) on ``ax`` with equal ground scales at ``aspect_lat``
    (deg N; default the middle latitude), axes labelled."""
    ax.set_xlim(*lon)
    ax.set_ylim(*lat)
    mid = 0.5 * (lat[0] + lat[1]) if aspect_lat is None else aspect_lat
    ax.set_aspect(1.0 / np.cos(np.deg2rad(mid)))
    ax.set_xlabel("longitude (deg E)")
    ax.set_ylabel("latitude (deg N)")


def _polys(geom: BaseGeometry) -> list[Polygon]:
    """The polygons of a Polygon or MultiPolygon."""
    return list(getattr(geom, "geoms", [geom]))


def render_map(env: Environment, out: Path, points: list[MapPoint] | None = None, dpi: int = 150) -> Path:
    """Draw the overview map to ``out`` (PNG) and return the path."""
    import cmocean
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.patches import Polygon as MplPolygon

    g = env.grid
    pts = list(points or [])
    pts.append(MapPoint(PAPER_WHALE_M1[0], PAPER_WHALE_M1[1], "M1 whale (paper)", "whale"))
    lon, lat = g.cell_lonlat()
    depth = np.ma.masked_where(g.land, g.depth)
    box = g.settings
    lon0, lon1, lat0, lat1 = box.lon_min, box.lon_max, box.lat_min, box.lat_max
    fig, ax = plt.subplots(figsize=(12, 8.4))
    mesh = ax.pcolormesh(
        lon,
        lat,
        depth,
        cmap=cmocean.cm.deep,
        shading="nearest",
        vmin=0,
        vmax=float(np.ceil(g.max_depth_m / 50) * 50),
        rasterized=True,
    )
    # cells the grid treats as land although GSHHG has sea there (drying flats, unresolved coves)
    ax.pcolormesh(
        lon,
        lat,
        np.ma.masked_where(~g.land, np.ones(g.shape)),
        cmap=ListedColormap(["#e9e3d3"]),
        shading="nearest",
        rasterized=True,
    )
    ax.add_collection(
        PolyCollection(
            [np.asarray(p.exterior.coords) for p in _polys(env.coastline.land_ll)],
            facecolors="#d9d0c1",
            edgecolors="#7a6f5f",
            linewidths=0.3,
        ),
        autolim=False,
    )
    ax.add_collection(
        PolyCollection(
            [np.asarray(p.exterior.coords) for p in _polys(env.coastline.lakes_ll)],
            facecolors="#bcd3e6",
            edgecolors="#7a6f5f",
            linewidths=0.2,
        ),
        autolim=False,
    )
    corridor = utm_geometry_to_ll(env.corridor)
    for poly in _polys(corridor):
        ax.add_patch(
            MplPolygon(
                np.asarray(poly.exterior.coords), closed=True, fc="#f5c04a", ec="#c98d00", lw=0.8, alpha=0.35
            )
        )
    for piece in env.lanes.pieces:
        if piece.kind == "separation_zone":
            for poly in _polys(piece.polygon_ll):
                ax.add_patch(
                    MplPolygon(
                        np.asarray(poly.exterior.coords), closed=True, fc="#c0392b", ec="none", alpha=0.5
                    )
                )
    clat, clon = env.centreline.to_latlon()
    ax.plot(clon, clat, color="white", lw=2.6, zorder=4)
    ax.plot(clon, clat, color="#b03a2e", lw=1.3, zorder=5)
    # outbound direction arrows every ~25 NM
    cl = env.centreline
    for s_nm in np.arange(12.5, cl.length_nm, 25.0):
        la, lo = cl.latlon_at(np.array([s_nm, s_nm + 0.5]) * METRES_PER_NM)
        ax.annotate(
            "",
            xy=(lo[1], la[1]),
            xytext=(lo[0], la[0]),
            arrowprops={"arrowstyle": "-|>", "color": "#b03a2e", "lw": 1.3},
            zorder=6,
        )
    sg = env.sightings
    ax.scatter(sg.lon, sg.lat, s=6, c="#ff7f0e", edgecolors="none", alpha=0.8, zorder=6)
    style: dict[str, dict[str, Any]] = {
        "departure": {"marker": "^", "color": "#2ecc71", "s": 110},
        "destination": {"marker": "s", "color": "#e74c3c", "s": 90},
        "whale": {"marker": "*", "color": "#f1c40f", "s": 220},
    }
    for p in pts:
        st = style.get(p.kind, style["whale"])
        ax.scatter(
            [p.lon],
            [p.lat],
            marker=st["marker"],
            s=st["s"],
            c=st["color"],
            edgecolors="black",
            linewidths=0.8,
            zorder=8,
        )
        ax.annotate(
            p.label,
            (p.lon, p.lat),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=8,
            zorder=9,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.75},
        )
    frame_lonlat(ax, (lon0, lon1), (lat0, lat1))
    ax.set_title(
        f"Salish Sea study area: merged bathymetry ({g.spacing_m:g} m, UTM 10N), outbound lane "
        f"{cl.length_nm:.1f} NM, {sg.n_points} SRKW sighting positions",
        fontsize=10,
    )
    cb = fig.colorbar(mesh, ax=ax, shrink=0.75, pad=0.02)
    cb.set_label("depth (m)")
    handles = [
        Patch(fc="#e9e3d3", ec="#7a6f5f", lw=0.3, label="land on the grid only (drying flats, unresolved)"),
        Patch(fc="#f5c04a", ec="#c98d00", alpha=0.5, label="lane corridor (33 CFR 167 + completed)"),
        Patch(fc="#c0392b", alpha=0.5, label="separation zones"),
        Line2D([], [], color="#b03a2e", lw=1.5, label="outbound centreline (Vancouver -> sea)"),
        Line2D(
            [], [], ls="", marker="o", ms=4, color="#ff7f0e", label="SRKW encounter positions (CWR 2017-24)"
        ),
        Line2D([], [], ls="", marker="^", ms=8, mfc="#2ecc71", mec="k", label="scenario departure"),
        Line2D([], [], ls="", marker="s", ms=7, mfc="#e74c3c", mec="k", label="scenario destination"),
        Line2D([], [], ls="", marker="*", ms=12, mfc="#f1c40f", mec="k", label="M1 whale"),
    ]
    ax.legend(handles=handles, loc="lower left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    return save_figure(fig, out, "map", dpi=dpi)
