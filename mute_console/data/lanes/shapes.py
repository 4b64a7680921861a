"""Polygon and polyline helpers of the lane construction (UTM m): polygons, lanes, centres, smoothing."""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

Pts = NDArray[np.float64]
"""An (n, 2) array of UTM x, y (m)."""


def _area(geom: BaseGeometry) -> float:
    return float(geom.area)


def valid_polygon(pts: Pts) -> Polygon:
    poly = Polygon(pts)
    if not poly.is_valid:
        valid = shapely.make_valid(poly)
        poly = valid if isinstance(valid, Polygon) else max(getattr(valid, "geoms", [valid]), key=_area)
    return shapely.geometry.polygon.orient(poly)


def lane_polygon(outer: Pts, inner: Pts) -> Polygon:
    """Lane between two boundary lines given in the same direction."""
    return valid_polygon(np.vstack([outer, inner[::-1]]))


def perp_distance(p: Pts, a: Pts, b: Pts) -> float:
    d = b - a
    return float(abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / np.hypot(*d))


def offset_polyline(edge: Pts, width: float, away_from: Pts) -> Pts:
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


def lane_beside(edge: Pts, zone: Polygon, anchor: Pts) -> tuple[Polygon, Pts, float]:
    """Complete the lane along a separation-zone ``edge`` up to the precautionary-area corner ``anchor``.

    The lane width is the perpendicular distance from ``anchor`` to the edge segment
    nearest to it; the outer line is the edge offset by that width away from the zone,
    with its end near ``anchor`` moved onto ``anchor``. Returns (polygon, outer line, width m).
    """
    d_first = np.hypot(*(anchor - edge[0]))
    d_last = np.hypot(*(anchor - edge[-1]))
    if d_first <= d_last:
        width = perp_distance(anchor, edge[0], edge[1])
    else:
        width = perp_distance(anchor, edge[-2], edge[-1])
    centroid = np.array(zone.centroid.coords[0])
    outer = offset_polyline(edge, width, centroid)
    if d_first <= d_last:
        outer[0] = anchor
    else:
        outer[-1] = anchor
    return lane_polygon(outer, edge), outer, width


def lane_centre(outer: Pts, inner: Pts, step_m: float = 250.0) -> Pts:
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


def chaikin(xy: Pts, iterations: int) -> Pts:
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
