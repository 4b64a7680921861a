"""Shipping lanes: 33 CFR 167 traffic separation schemes, completed into one corridor.

The shared excerpt (``lanes/cfr167_excerpts.json``) has the Juan de Fuca
schemes (167.1311, 167.1313, 167.1314) complete, but only parts (a)-(f) of the
Haro Strait / Boundary Pass scheme (167.1331, nothing north of 48.49 N) and of
the Strait of Georgia scheme (167.1332, nothing north of 49.06 N). This module

1. builds the known pieces as polygons in UTM 10N (lanes from their outer line
   and the separation-zone edge, separation zones, precautionary areas);
2. completes the lanes beside the two separation zones whose lanes are missing
   (167.1331(f), 167.1332(f)) by offsetting the zone edge by the lane width
   measured where the lane meets the adjoining precautionary area;
3. joins the junction of 167.1311/1313/1314 with the convex hull of the
   adjoining lane ends (its own definition, 167.1312, is not in the excerpt);
4. fills the two gaps (Vancouver -> Strait of Georgia scheme; Strait of
   Georgia scheme -> Boundary Pass -> Haro Strait) with a least-cost path
   through deep water on the bathymetry grid, smoothed, buffered to the scheme
   width and clipped to the sea;
5. assembles the OUTBOUND centreline (Vancouver -> sea) through the centres of
   the outbound lanes.

``docs/data.md`` describes every step and parameter.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import sparse
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from mute_console.data.bathymetry import BathymetryGrid
from mute_console.data.coastline import Coastline, utm_geometry_to_ll
from mute_console.data.geo import (
    METRES_PER_NM,
    cumulative_length_m,
    lonlat_to_utm,
    polyline_length_m,
    utm_to_lonlat,
)
from mute_console.errors import MuteError
from mute_console.paths import cache_dir, data_file

log = logging.getLogger(__name__)

LANES_FILE = "lanes/cfr167_excerpts.json"
LANES_VERSION = 3
"""Bump when the lane construction changes, so cached lanes are rebuilt."""

PieceKind = Literal["lane", "separation_zone", "precautionary_area", "gap_corridor"]
Direction = Literal["outbound", "inbound", "other", "both"]


@dataclass(frozen=True)
class LaneSettings:
    """Parameters of the lane completion (m, deg)."""

    berth_lat: float = 49.2905
    berth_lon: float = -123.0900
    berth_name: str = "Port of Vancouver: Vancouver Harbour off Centerm / Ballantyne"
    route_min_depth_m: float = 10.0
    """Cells shallower than this (m) are impassable for the gap paths."""
    deep_ref_m: float = 100.0
    """Depth (m) from which water counts as fully 'deep' (no depth penalty)."""
    depth_weight: float = 3.0
    """Extra cost per metre travelled in very shallow water (dimensionless)."""
    shore_ref_m: float = 1000.0
    """Distance from land (m) below which a proximity penalty applies."""
    shore_weight: float = 2.0
    """Extra cost per metre travelled right next to land (dimensionless)."""
    gap_half_width_m: float | None = None
    """Half width (m) of the completed corridor; None = half the known scheme width at the gap ends."""
    crop_margin_m: float = 15_000.0
    """Margin (m) around a gap's end points of the grid window searched."""
    check_step_m: float = 50.0
    """Spacing (m) of the samples used to check a smoothed path stays in deep water."""
    offing_nm: float = 8.0
    """Open-sea leg (NM) beyond the western end of the JdF scheme, on the lane's final heading."""


DEFAULT_LANES = LaneSettings()


# --------------------------------------------------------------- centreline
class Centreline:
    """A route line in UTM 10N metres with along-track helpers (distances in m or NM)."""

    def __init__(self, coords: ArrayLike) -> None:
        xy = np.asarray(coords, dtype=float)
        keep = np.concatenate([[True], np.any(np.abs(np.diff(xy, axis=0)) > 1e-6, axis=1)])
        self.xy: NDArray[np.float64] = xy[keep]
        self.s: NDArray[np.float64] = cumulative_length_m(self.xy)
        """Cumulative along-track distance (m) of each vertex."""

    @cached_property
    def line(self) -> LineString:
        """The centreline as a shapely LineString (UTM m)."""
        return LineString(self.xy)

    @property
    def length_m(self) -> float:
        """Total length (m)."""
        return float(self.s[-1])

    @property
    def length_nm(self) -> float:
        """Total length (NM)."""
        return self.length_m / METRES_PER_NM

    @property
    def start_xy(self) -> tuple[float, float]:
        """First point (m)."""
        return (float(self.xy[0, 0]), float(self.xy[0, 1]))

    @property
    def end_xy(self) -> tuple[float, float]:
        """Last point (m)."""
        return (float(self.xy[-1, 0]), float(self.xy[-1, 1]))

    def point_at(self, distance_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """UTM (x, y) (m) at along-track distance(s) (m), clipped to [0, length]."""
        d = np.clip(np.asarray(distance_m, dtype=float), 0.0, self.length_m)
        return np.interp(d, self.s, self.xy[:, 0]), np.interp(d, self.s, self.xy[:, 1])

    def point_at_nm(self, distance_nm: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """UTM (x, y) (m) at along-track distance(s) in NM."""
        return self.point_at(np.asarray(distance_nm, dtype=float) * METRES_PER_NM)

    def latlon_at(self, distance_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon) (deg) at along-track distance(s) (m)."""
        x, y = self.point_at(distance_m)
        lon, lat = utm_to_lonlat(x, y)
        return lat, lon

    def heading_at(self, distance_m: ArrayLike) -> NDArray[np.float64]:
        """Course over ground (deg true, clockwise from grid north) at along-track distance(s) (m)."""
        d = np.clip(np.asarray(distance_m, dtype=float), 0.0, self.length_m)
        k = np.clip(np.searchsorted(self.s, d, side="right") - 1, 0, len(self.s) - 2)
        dx, dy = np.diff(self.xy, axis=0)[k].T
        return np.mod(np.degrees(np.arctan2(dx, dy)), 360.0)

    def distance_along(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Along-track distance (m) of the closest centreline point to UTM point(s) (m)."""
        pts = shapely.points(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(shapely.line_locate_point(self.line, pts), dtype=float)

    def distance_along_nm(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Along-track distance (NM) of the closest centreline point to UTM point(s) (m)."""
        return self.distance_along(x, y) / METRES_PER_NM

    def cross_track_m(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Unsigned distance (m) from UTM point(s) to the centreline."""
        pts = shapely.points(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(shapely.distance(self.line, pts), dtype=float)

    def sample(self, step_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Points every ``step_m`` (m) including both ends: (x, y, along-track s) in m."""
        n = max(int(np.ceil(self.length_m / step_m)), 1)
        s = np.linspace(0.0, self.length_m, n + 1)
        x, y = self.point_at(s)
        return x, y, s

    def to_latlon(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Vertex latitudes and longitudes (deg)."""
        lon, lat = utm_to_lonlat(self.xy[:, 0], self.xy[:, 1])
        return lat, lon


# ------------------------------------------------------------------- result
@dataclass
class TSSPiece:
    """One polygon of the lane system (UTM m). ``completed`` = derived here, not in 33 CFR 167."""

    name: str
    section: str
    kind: PieceKind
    direction: Direction
    completed: bool
    polygon: Polygon

    @property
    def polygon_ll(self) -> BaseGeometry:
        """The polygon in lon/lat (deg)."""
        return utm_geometry_to_ll(self.polygon)


@dataclass
class RouteLeg:
    """A stretch of the outbound centreline: along-track start/end (m) and how it was obtained."""

    name: str
    start_m: float
    end_m: float
    completed: bool


@dataclass
class ShippingLanes:
    """The completed lane system: pieces, one corridor polygon and the outbound centreline (UTM m)."""

    pieces: list[TSSPiece]
    corridor: Polygon
    centreline: Centreline
    legs: list[RouteLeg]
    gap_paths: list[LineString]
    settings: LaneSettings
    lane_widths_m: dict[str, float] = field(default_factory=dict)
    loaded_from_cache: bool = False

    @property
    def corridor_ll(self) -> BaseGeometry:
        """Corridor polygon in lon/lat (deg)."""
        return utm_geometry_to_ll(self.corridor)

    @property
    def length_nm(self) -> float:
        """Outbound centreline length (NM)."""
        return self.centreline.length_nm

    @cached_property
    def outbound_corridor(self) -> Polygon:
        """Where an outbound ship may sail (UTM m): the corridor minus separation zones and inbound lanes.

        The completed gap corridors and precautionary areas stay; of what is left,
        the part holding the outbound centreline is returned.
        """
        banned = shapely.union_all(
            [p.polygon for p in self.pieces if p.kind == "separation_zone" or p.direction == "inbound"]
        )
        allowed = shapely.difference(self.corridor, banned)
        if isinstance(allowed, MultiPolygon):
            allowed = max(allowed.geoms, key=lambda g: g.intersection(self.centreline.line).length)
        if not isinstance(allowed, Polygon):
            raise MuteError(f"the outbound corridor is a {allowed.geom_type}, not a polygon")
        return allowed

    @property
    def completed_fraction(self) -> float:
        """Fraction of the centreline length that lies in completed (not regulated) legs."""
        done = sum(leg.end_m - leg.start_m for leg in self.legs if leg.completed)
        return done / max(self.centreline.length_m, 1.0)

    def in_corridor_xy(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """True where UTM point(s) (m) fall inside (or on) the corridor polygon."""
        return np.asarray(
            shapely.intersects_xy(self.corridor, np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        )

    def to_json(self) -> dict[str, Any]:
        """Serialisable form (WKT geometries) for the cache."""
        return {
            "pieces": [
                {
                    "name": p.name,
                    "section": p.section,
                    "kind": p.kind,
                    "direction": p.direction,
                    "completed": p.completed,
                    "wkt": p.polygon.wkt,
                }
                for p in self.pieces
            ],
            "corridor": self.corridor.wkt,
            "centreline": self.centreline.xy.tolist(),
            "legs": [asdict(leg) for leg in self.legs],
            "gap_paths": [g.wkt for g in self.gap_paths],
            "lane_widths_m": self.lane_widths_m,
        }

    @classmethod
    def from_json(cls, doc: dict[str, Any], settings: LaneSettings) -> ShippingLanes:
        """Inverse of :meth:`to_json`."""
        return cls(
            pieces=[
                TSSPiece(
                    name=p["name"],
                    section=p["section"],
                    kind=p["kind"],
                    direction=p["direction"],
                    completed=bool(p["completed"]),
                    polygon=shapely.from_wkt(p["wkt"]),
                )
                for p in doc["pieces"]
            ],
            corridor=shapely.from_wkt(doc["corridor"]),
            centreline=Centreline(doc["centreline"]),
            legs=[RouteLeg(**leg) for leg in doc["legs"]],
            gap_paths=[shapely.from_wkt(g) for g in doc["gap_paths"]],
            settings=settings,
            lane_widths_m={k: float(v) for k, v in doc["lane_widths_m"].items()},
            loaded_from_cache=True,
        )


# --------------------------------------------------------------- CFR parsing
Pts = NDArray[np.float64]


def _section(doc: dict[str, Any], prefix: str) -> dict[str, Any]:
    for key, value in doc.items():
        if key.startswith(prefix) and isinstance(value, dict):
            return value
    raise MuteError(f"lanes file has no section {prefix} (33 CFR 167)")


def _part(sec: dict[str, Any], key: str) -> list[list[float]]:
    if key in sec:
        return sec[key]
    for k, v in sec.items():
        if k.startswith(f"{key}_"):
            return v
    raise MuteError(f"lanes file: part {key!r} missing in a 33 CFR 167 section")


def cfr_points_to_utm(raw: Sequence[Sequence[float]]) -> Pts:
    """``[lat_deg, lat_min, lon_deg, lon_min]`` rows (N/W) to an (n, 2) array of UTM x, y (m)."""
    a = np.asarray(raw, dtype=float)
    if a.ndim != 2 or a.shape[1] != 4:
        raise MuteError("lanes file: each point must be [lat_deg, lat_min, lon_deg, lon_min]")
    lat = a[:, 0] + a[:, 1] / 60.0
    lon = -(a[:, 2] + a[:, 3] / 60.0)
    x, y = lonlat_to_utm(lon, lat)
    return np.column_stack([x, y])


# ------------------------------------------------------------ geometry help
def _area(geom: BaseGeometry) -> float:
    return float(geom.area)


def _polygon(pts: Pts) -> Polygon:
    poly = Polygon(pts)
    if not poly.is_valid:
        valid = shapely.make_valid(poly)
        poly = valid if isinstance(valid, Polygon) else max(getattr(valid, "geoms", [valid]), key=_area)
    return shapely.geometry.polygon.orient(poly)


def _lane_polygon(outer: Pts, inner: Pts) -> Polygon:
    """Lane between two boundary lines given in the same direction."""
    return _polygon(np.vstack([outer, inner[::-1]]))


def _perp_distance(p: Pts, a: Pts, b: Pts) -> float:
    d = b - a
    return float(abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / np.hypot(*d))


def _offset_polyline(edge: Pts, width: float, away_from: Pts) -> Pts:
    """Offset a polyline by ``width`` (m) to the side away from ``away_from`` (mitred vertices)."""
    seg = np.diff(edge, axis=0)
    seg /= np.hypot(seg[:, 0], seg[:, 1])[:, None]
    normals = np.column_stack([-seg[:, 1], seg[:, 0]])  # left normals
    mid = edge.mean(axis=0)
    if np.dot(normals.mean(axis=0), away_from - mid) > 0:
        normals = -normals
    vert = np.empty_like(edge)
    vert[0], vert[-1] = normals[0], normals[-1]
    for k in range(1, len(edge) - 1):
        m = normals[k - 1] + normals[k]
        m /= np.hypot(*m)
        vert[k] = m / max(float(np.dot(m, normals[k])), 0.2)
    return edge + width * vert


def _lane_beside(edge: Pts, zone: Polygon, anchor: Pts) -> tuple[Polygon, Pts, float]:
    """Complete the lane along a separation-zone ``edge`` up to the precautionary-area corner ``anchor``.

    The lane width is the perpendicular distance from ``anchor`` to the edge segment
    nearest to it; the outer line is the edge offset by that width away from the zone,
    with its end near ``anchor`` moved onto ``anchor``. Returns (polygon, outer line, width m).
    """
    d_first = np.hypot(*(anchor - edge[0]))
    d_last = np.hypot(*(anchor - edge[-1]))
    if d_first <= d_last:
        width = _perp_distance(anchor, edge[0], edge[1])
    else:
        width = _perp_distance(anchor, edge[-2], edge[-1])
    centroid = np.array(zone.centroid.coords[0])
    outer = _offset_polyline(edge, width, centroid)
    if d_first <= d_last:
        outer[0] = anchor
    else:
        outer[-1] = anchor
    return _lane_polygon(outer, edge), outer, width


def _lane_centre(outer: Pts, inner: Pts, step_m: float = 250.0) -> Pts:
    """Centre line of a lane bounded by ``outer`` and ``inner`` (same direction), in the same direction.

    End points are the midpoints of the end points; interior points are midpoints
    between samples of the inner line and their nearest points on the outer line.
    """
    inner_l, outer_l = LineString(inner), LineString(outer)
    n = max(int(inner_l.length / step_m), 2)
    t = np.linspace(0.0, inner_l.length, n + 1)[1:-1]
    pin = shapely.line_interpolate_point(inner_l, t)
    pout = shapely.line_interpolate_point(outer_l, shapely.line_locate_point(outer_l, pin))
    mids = (shapely.get_coordinates(pin) + shapely.get_coordinates(pout)) / 2.0
    return np.vstack([(outer[0] + inner[0]) / 2.0, mids, (outer[-1] + inner[-1]) / 2.0])


def _chaikin(xy: Pts, iterations: int) -> Pts:
    """Chaikin corner cutting with fixed end points."""
    for _ in range(iterations):
        if len(xy) < 3:
            break
        p, q = xy[:-1], xy[1:]
        cut = np.empty((2 * len(p), 2))
        cut[0::2] = 0.75 * p + 0.25 * q
        cut[1::2] = 0.25 * p + 0.75 * q
        xy = np.vstack([xy[0], cut[1:-1], xy[-1]])
    return xy


# ------------------------------------------------------------ known pieces
@dataclass
class _Known:
    pieces: list[TSSPiece]
    outbound_centres: dict[str, Pts]
    widths: dict[str, float]
    gap_points: dict[str, Pts]
    scheme_widths: dict[str, float]


def _build_known(doc: dict[str, Any]) -> _Known:
    P = cfr_points_to_utm
    pieces: list[TSSPiece] = []
    centres: dict[str, Pts] = {}
    widths: dict[str, float] = {}

    def add(
        name: str, section: str, kind: PieceKind, direction: Direction, poly: Polygon, done: bool = False
    ) -> None:
        pieces.append(TSSPiece(name, section, kind, direction, done, poly))

    # 167.1311 Strait of Juan de Fuca, western part (outbound = north-westbound lane, north side).
    s = _section(doc, "167.1311")
    sep = P(_part(s, "sep_zone"))
    nw_outer, se_outer = P(_part(s, "NW_bound_lane_outer")), P(_part(s, "SE_bound_lane_outer"))
    sep_s, sep_n = sep[:4], sep[4:]  # south edge W->E, north edge E->W
    add("JdF west separation zone", "167.1311", "separation_zone", "both", _polygon(sep))
    add("JdF west north-westbound lane", "167.1311", "lane", "outbound", _lane_polygon(nw_outer, sep_n))
    add("JdF west south-eastbound lane", "167.1311", "lane", "inbound", _lane_polygon(se_outer, sep_s))
    centres["jdf_west"] = _lane_centre(nw_outer, sep_n, step_m=500.0)
    widths["jdf_west_end"] = float(np.hypot(*(nw_outer[-1] - sep_n[-1])))  # lane width at 125 W

    # 167.1313 Juan de Fuca, northern part (Victoria approach): outbound = southbound lane, west side.
    s = _section(doc, "167.1313")
    sep13 = P(_part(s, "sep_zone"))
    sb_outer, nb_outer = P(_part(s, "SB_lane_outer")), P(_part(s, "NB_lane_outer"))
    add("Victoria approach separation zone", "167.1313", "separation_zone", "both", _polygon(sep13))
    add(
        "Victoria approach southbound lane",
        "167.1313",
        "lane",
        "outbound",
        _lane_polygon(sb_outer, sep13[[0, 1]]),
    )
    add(
        "Victoria approach northbound lane",
        "167.1313",
        "lane",
        "inbound",
        _lane_polygon(nb_outer, sep13[[3, 2]]),
    )
    centres["victoria"] = _lane_centre(sb_outer, sep13[[0, 1]])

    # 167.1314 Juan de Fuca, eastern part (to Puget Sound): not on the Vancouver route.
    s = _section(doc, "167.1314")
    sep14 = P(_part(s, "sep_zone"))
    wb_outer, eb_outer = P(_part(s, "WB_lane_outer")), P(_part(s, "EB_lane_outer"))
    add("JdF east separation zone", "167.1314", "separation_zone", "other", _polygon(sep14))
    add("JdF east westbound lane", "167.1314", "lane", "other", _lane_polygon(wb_outer, sep14[[0, 1]]))
    add("JdF east eastbound lane", "167.1314", "lane", "other", _lane_polygon(eb_outer, sep14[[2, 3]]))

    # Junction of 1311/1313/1314 (167.1312 is not in the excerpt): hull of the adjoining lane ends.
    junction_pts = np.vstack(
        [
            sb_outer[-1],
            sep13[[1, 2]],
            nb_outer[-1],
            nw_outer[0],
            sep[[3, 4]],
            se_outer[-1],
            wb_outer[-1],
            sep14[[1, 2]],
            eb_outer[0],
        ]
    )
    junction = shapely.convex_hull(shapely.multipoints(junction_pts))
    if not isinstance(junction, Polygon):
        raise MuteError("the JdF lane ends do not span an area")
    add(
        "JdF junction area (hull of lane ends)",
        "167.1312*",
        "precautionary_area",
        "both",
        junction,
        done=True,
    )

    # 167.1331 Haro Strait and Boundary Pass, parts (a)-(f).
    s = _section(doc, "167.1331")
    v_area = _polygon(P(_part(s, "a")))
    b = P(_part(s, "b"))  # south edge b0..b2 (W->E), north edge b3..b5 (E->W)
    c_outer, d_outer = P(_part(s, "c")), P(_part(s, "d"))
    di = P(_part(s, "e"))[:4]  # DI precautionary area; e0 SW, e1 SE, e2 NE, e3 NW corner
    f = P(_part(s, "f"))  # partial zone: F0-F1-F2 east edge (S->N), F3 north tip, F4 south-west
    add("Precautionary area V (Victoria)", "167.1331(a)", "precautionary_area", "both", v_area)
    add("Haro south separation zone", "167.1331(b)", "separation_zone", "both", _polygon(b))
    add("Haro south eastbound lane", "167.1331(c)", "lane", "inbound", _lane_polygon(c_outer, b[:3]))
    add("Haro south westbound lane", "167.1331(d)", "lane", "outbound", _lane_polygon(d_outer, b[3:]))
    add("Precautionary area DI (Discovery Island)", "167.1331(e)", "precautionary_area", "both", _polygon(di))
    f_zone = _polygon(f)
    add("Haro Strait separation zone (partial)", "167.1331(f)", "separation_zone", "both", f_zone)
    centres["haro_south"] = _lane_centre(d_outer, b[3:])
    haro_out_edge = f[[3, 4]]  # west edge, N -> S (southbound = outbound)
    haro_in_edge = f[[0, 1, 2]]  # east edge, S -> N
    poly, haro_out_outer, w = _lane_beside(haro_out_edge, f_zone, di[3])
    add("Haro Strait southbound lane (completed)", "167.1331(f)*", "lane", "outbound", poly, done=True)
    widths["haro_southbound"] = w
    centres["haro"] = _lane_centre(haro_out_outer, haro_out_edge)
    poly, haro_in_outer, w = _lane_beside(haro_in_edge, f_zone, di[2])
    add("Haro Strait northbound lane (completed)", "167.1331(f)*", "lane", "inbound", poly, done=True)
    widths["haro_northbound"] = w

    # 167.1332 Strait of Georgia, parts (a)-(f).
    s = _section(doc, "167.1332")
    gs = _polygon(P(_part(s, "a")))
    bg = P(_part(s, "b"))  # NE edge bg0->bg1 (SE->NW), SW edge bg2->bg3 (NW->SE)
    cg_outer, dg_outer = P(_part(s, "c")), P(_part(s, "d"))
    pr = P(_part(s, "e"))  # PR area: pr0 S, pr1 E, pr2 N, pr3 W corner
    fg = P(_part(s, "f"))  # NE edge fg0->fg1 (SE->NW), SW edge fg2->fg3 (NW->SE)
    add("Precautionary area GS (Boundary Pass east)", "167.1332(a)", "precautionary_area", "both", gs)
    add("Georgia south separation zone", "167.1332(b)", "separation_zone", "both", _polygon(bg))
    add(
        "Georgia south north-westbound lane",
        "167.1332(c)",
        "lane",
        "inbound",
        _lane_polygon(cg_outer, bg[[0, 1]]),
    )
    add(
        "Georgia south south-eastbound lane",
        "167.1332(d)",
        "lane",
        "outbound",
        _lane_polygon(dg_outer, bg[[2, 3]]),
    )
    add("Precautionary area PR (Point Roberts)", "167.1332(e)", "precautionary_area", "both", _polygon(pr))
    fg_zone = _polygon(fg)
    add("Georgia north separation zone", "167.1332(f)", "separation_zone", "both", fg_zone)
    centres["georgia_south"] = _lane_centre(dg_outer, bg[[2, 3]])
    sog_out_edge = fg[[2, 3]]  # SW edge NW -> SE (south-eastbound = outbound)
    sog_in_edge = fg[[0, 1]]  # NE edge SE -> NW
    poly, sog_out_outer, w = _lane_beside(sog_out_edge, fg_zone, pr[3])
    add("Georgia north south-eastbound lane (completed)", "167.1332(f)*", "lane", "outbound", poly, done=True)
    widths["georgia_southeastbound"] = w
    centres["georgia_north"] = _lane_centre(sog_out_outer, sog_out_edge)
    poly, sog_in_outer, w = _lane_beside(sog_in_edge, fg_zone, pr[2])
    add("Georgia north north-westbound lane (completed)", "167.1332(f)*", "lane", "inbound", poly, done=True)
    widths["georgia_northwestbound"] = w

    # Full scheme widths where the gaps start/end (outer line to outer line), for the gap corridors.
    scheme_widths = {
        "georgia_north_end": float(np.hypot(*(sog_out_outer[0] - sog_in_outer[-1]))),
        "georgia_south_end": float(np.hypot(*(dg_outer[-1] - cg_outer[0]))),
        "haro_north_end": float(np.hypot(*(haro_out_outer[0] - haro_in_outer[-1]))),
    }
    gap_points = {
        "georgia_north_entry": centres["georgia_north"][0],
        "georgia_south_exit": centres["georgia_south"][-1],
        "haro_north_entry": centres["haro"][0],
    }
    return _Known(pieces, centres, widths, gap_points, scheme_widths)


# ------------------------------------------------------------ gap routing
class _GapRouter:
    """Least-cost paths through deep water on the bathymetry grid (8-connected Dijkstra)."""

    def __init__(self, grid: BathymetryGrid, coast: Coastline, blocked: BaseGeometry, settings: LaneSettings):
        self.grid = grid
        self.coast = coast
        self.blocked = blocked
        shapely.prepare(blocked)
        self.settings = settings
        X, Y = np.meshgrid(grid.x, grid.y)
        self.blocked_cells = np.asarray(shapely.intersects_xy(blocked, X, Y))
        d = grid.depth.astype(float)
        dist = grid.distance_to_land_m()
        st = settings
        self.passable = grid.water & (d >= st.route_min_depth_m) & ~self.blocked_cells
        shallow = np.clip((st.deep_ref_m - d) / st.deep_ref_m, 0.0, 1.0)
        near = np.clip(1.0 - dist / st.shore_ref_m, 0.0, 1.0)
        self.cost = 1.0 + st.depth_weight * shallow**2 + st.shore_weight * near

    def path_ok(self, xy: Pts) -> bool:
        """True if a polyline stays in passable, non-blocked, non-GSHHG-land water."""
        line = LineString(xy)
        n = max(int(line.length / self.settings.check_step_m), 2)
        pts = shapely.line_interpolate_point(line, np.linspace(0.0, line.length, n + 1))
        px, py = shapely.get_coordinates(pts).T
        iy, ix, on = self.grid.cell_index(px, py)
        ok = on & self.grid.water[iy, ix]
        ok &= self.grid.depth_xy(px, py) >= self.settings.route_min_depth_m
        ok &= ~self.coast.is_land_xy(px, py)
        ok &= ~np.asarray(shapely.intersects_xy(self.blocked, px, py))
        return bool(ok.all())

    def route(self, start: Pts, end: Pts, name: str) -> Pts:
        """Smoothed least-cost path from ``start`` to ``end`` (UTM m), end points included exactly."""
        g, st = self.grid, self.settings
        m = st.crop_margin_m
        x0, x1 = min(start[0], end[0]) - m, max(start[0], end[0]) + m
        y0, y1 = min(start[1], end[1]) - m, max(start[1], end[1]) + m
        ix = np.flatnonzero((g.x >= x0) & (g.x <= x1))
        iy = np.flatnonzero((g.y >= y0) & (g.y <= y1))
        sl = (slice(iy[0], iy[-1] + 1), slice(ix[0], ix[-1] + 1))
        passable = self.passable[sl]
        cost = self.cost[sl]
        ny, nx = passable.shape
        node = -np.ones((ny, nx), dtype=np.int64)
        node[passable] = np.arange(int(passable.sum()))
        rows, cols, wts = [], [], []
        s = g.spacing_m
        for dj, di in ((0, 1), (1, 0), (1, 1), (1, -1)):
            a = passable[max(0, -dj) : ny - max(0, dj), max(0, -di) : nx - max(0, di)]
            jj, ii = np.nonzero(a)
            jj, ii = jj + max(0, -dj), ii + max(0, -di)
            j2, i2 = jj + dj, ii + di
            ok = (j2 >= 0) & (j2 < ny) & (i2 >= 0) & (i2 < nx)
            jj, ii, j2, i2 = jj[ok], ii[ok], j2[ok], i2[ok]
            ok = passable[j2, i2]
            if dj and di:  # no corner cutting: both orthogonal neighbours passable
                ok &= passable[jj, i2] & passable[j2, ii]
            jj, ii, j2, i2 = jj[ok], ii[ok], j2[ok], i2[ok]
            step = s * (np.sqrt(2.0) if dj and di else 1.0)
            rows.append(node[jj, ii])
            cols.append(node[j2, i2])
            wts.append(step * 0.5 * (cost[jj, ii] + cost[j2, i2]))
        nn = int(passable.sum())
        graph = sparse.csr_matrix(
            (np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))), shape=(nn, nn)
        )
        cy, cx = np.nonzero(passable)
        px, py = g.x[sl[1]][cx], g.y[sl[0]][cy]

        def nearest(p: Pts) -> int:
            return int(np.argmin((px - p[0]) ** 2 + (py - p[1]) ** 2))

        a_node, b_node = nearest(start), nearest(end)
        dist, pred = dijkstra(graph, directed=False, indices=a_node, return_predecessors=True)
        if not np.isfinite(dist[b_node]):
            raise MuteError(f"lane completion failed: no deep-water path for the {name} gap")
        chain = [b_node]
        while chain[-1] != a_node:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        raw = np.vstack([start, np.column_stack([px[chain], py[chain]]), end])
        for tol, iters in ((2.0 * s, 4), (1.0 * s, 4), (0.5 * s, 3), (0.0, 2)):
            cand = shapely.get_coordinates(LineString(raw).simplify(tol)) if tol > 0 else raw
            cand = _chaikin(cand, iters)
            if self.path_ok(cand):
                log.debug("gap %s: smoothed with tolerance %.0f m, %d Chaikin passes", name, tol, iters)
                return cand
        log.warning("gap %s: smoothed paths leave deep water; using the raw grid path", name)
        return raw


# ----------------------------------------------------------------- build
def _offing_leg(lane_centre: Pts, offing_nm: float) -> Pts | None:
    """Straight leg of ``offing_nm`` continuing the last lane segment's heading (UTM m), or None."""
    if offing_nm <= 0:
        return None
    end = lane_centre[-1]
    heading = end - lane_centre[-2]
    heading = heading / np.hypot(*heading)
    n = max(2, int(np.ceil(offing_nm * METRES_PER_NM / 500.0)) + 1)
    steps = np.linspace(0.0, offing_nm * METRES_PER_NM, n)[1:]
    return end + steps[:, None] * heading[None, :]


def _gap_corridor(path: Pts, half_width: float, coast: Coastline) -> BaseGeometry:
    line = LineString(path)
    buf = line.buffer(half_width)
    land = shapely.clip_by_rect(coast.land_utm, *buf.bounds)
    sea = buf.difference(land)
    parts = [g for g in getattr(sea, "geoms", [sea]) if g.intersects(line)]
    return shapely.union_all([*parts, line.buffer(25.0)])


def build_lanes(
    grid: BathymetryGrid, coast: Coastline, settings: LaneSettings = DEFAULT_LANES
) -> ShippingLanes:
    """Build the completed lane system from the lanes file and the bathymetry grid."""
    path = data_file(LANES_FILE, "33 CFR 167 traffic separation scheme coordinates")
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise MuteError(f"cannot read lanes file {path}: {exc}") from exc
    known = _build_known(doc)
    berth = np.array(lonlat_to_utm(settings.berth_lon, settings.berth_lat), dtype=float)
    if not bool(grid.is_water_xy(berth[0], berth[1])):
        raise MuteError(
            f"berth {settings.berth_lat:.4f} N {settings.berth_lon:.4f} E is not in water "
            "on the bathymetry grid"
        )
    blocked = shapely.union_all(
        [p.polygon for p in known.pieces if p.kind == "separation_zone" or p.direction == "inbound"]
    )
    router = _GapRouter(grid, coast, blocked, settings)
    gp = known.gap_points
    gap_a = router.route(berth, gp["georgia_north_entry"], "Vancouver - Strait of Georgia")
    gap_b = router.route(gp["georgia_south_exit"], gp["haro_north_entry"], "Boundary Pass - Haro Strait")

    sw = known.scheme_widths
    hw = settings.gap_half_width_m
    hw_a = hw if hw is not None else 0.5 * sw["georgia_north_end"]
    hw_b = hw if hw is not None else 0.25 * (sw["georgia_south_end"] + sw["haro_north_end"])
    c = known.outbound_centres
    legs_xy: list[tuple[str, Pts, bool]] = [
        ("Vancouver Harbour - Strait of Georgia (completed, least-cost)", gap_a, True),
        ("Georgia north south-eastbound lane (completed, offset)", c["georgia_north"], True),
        ("PR precautionary area + Georgia south south-eastbound lane", c["georgia_south"], False),
        ("GS - Boundary Pass - Haro Strait (completed, least-cost)", gap_b, True),
        ("Haro Strait southbound lane (completed, offset)", c["haro"], True),
        ("DI precautionary area + Haro south westbound lane", c["haro_south"], False),
        ("V precautionary area + Victoria approach southbound lane", c["victoria"], False),
        ("JdF junction + JdF west north-westbound lane", c["jdf_west"], False),
    ]
    offing = _offing_leg(c["jdf_west"], settings.offing_nm)
    if offing is not None:
        legs_xy.append(("Offing: open sea west of the JdF scheme (completed, straight)", offing, True))
    coords: list[Pts] = []
    legs: list[RouteLeg] = []
    s_total = 0.0
    prev: Pts | None = None
    for name, xy, done in legs_xy:
        pts = xy if prev is None else np.vstack([prev, xy])
        seg = polyline_length_m(pts)
        legs.append(RouteLeg(name, s_total, s_total + seg, done))
        s_total += seg
        coords.append(xy)
        prev = xy[-1:]
    centreline = Centreline(np.vstack(coords))

    pieces = list(known.pieces)
    completed_corridors = [
        ("Vancouver - Strait of Georgia corridor (completed)", gap_a, hw_a),
        ("Boundary Pass - Haro Strait corridor (completed)", gap_b, hw_b),
    ]
    if offing is not None:
        half_offing = 0.5 * known.widths["jdf_west_end"]
        completed_corridors.append(
            ("Offing corridor (completed)", np.vstack([c["jdf_west"][-1:], offing]), half_offing)
        )
    for name, gap, half in completed_corridors:
        pieces.append(
            TSSPiece(name, "completed", "gap_corridor", "both", True, _gap_corridor(gap, half, coast))  # type: ignore[arg-type]
        )
    route_parts = [p.polygon.buffer(1.0) for p in pieces if p.section not in ("167.1314",)]
    corridor = shapely.union_all([*route_parts, centreline.line.buffer(25.0)])
    if isinstance(corridor, MultiPolygon):
        main = max(corridor.geoms, key=lambda g: g.intersection(centreline.line).length)
        log.warning("lane corridor had %d parts; keeping the one along the centreline", len(corridor.geoms))
        corridor = main
    if not isinstance(corridor, Polygon) or not corridor.buffer(1.0).covers(centreline.line):
        raise MuteError("lane corridor does not contain the outbound centreline")
    widths = dict(known.widths)
    widths.update({f"scheme_{k}": v for k, v in sw.items()})
    widths["gap_half_width_vancouver"] = hw_a
    widths["gap_half_width_haro"] = hw_b
    return ShippingLanes(
        pieces=pieces,
        corridor=corridor,
        centreline=centreline,
        legs=legs,
        gap_paths=[LineString(gap_a), LineString(gap_b)],
        settings=settings,
        lane_widths_m=widths,
    )


def lanes_cache_path(grid_key: str, settings: LaneSettings) -> Path:
    """Cache file of the completed lanes for a grid cache key and lane settings."""
    lanes_path = data_file(LANES_FILE, "33 CFR 167 traffic separation scheme coordinates")
    st = lanes_path.stat()
    payload = {
        "version": LANES_VERSION,
        "grid": grid_key,
        "settings": asdict(settings),
        "lanes_file": [lanes_path.name, st.st_size, st.st_mtime_ns],
    }
    key = hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]
    return cache_dir() / f"lanes_{key}.json"


def load_lanes(
    grid: BathymetryGrid,
    coast: Coastline,
    grid_key: str,
    settings: LaneSettings = DEFAULT_LANES,
    rebuild: bool = False,
) -> ShippingLanes:
    """Completed lanes from the cache if valid, else built and cached."""
    path = lanes_cache_path(grid_key, settings)
    if path.is_file() and not rebuild:
        try:
            return ShippingLanes.from_json(json.loads(path.read_text()), settings)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            log.warning("ignoring unreadable lanes cache %s (%s)", path, exc)
    lanes = build_lanes(grid, coast, settings)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(lanes.to_json()))
    tmp.replace(path)
    return lanes


def berth_point(settings: LaneSettings = DEFAULT_LANES) -> Point:
    """The departure berth as a UTM point (m)."""
    x, y = lonlat_to_utm(settings.berth_lon, settings.berth_lat)
    return Point(float(x), float(y))
