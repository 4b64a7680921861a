"""The gaps between the known schemes: least-cost deep-water paths on the bathymetry grid, their corridors,
and the open-sea offing leg (step 4 of :mod:`mute_console.data.lanes`)."""

from __future__ import annotations

import logging

import numpy as np
import shapely
from scipy import sparse
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from mute_console.data.bathymetry import BathymetryGrid
from mute_console.data.coastline import Coastline
from mute_console.data.geo import METRES_PER_NM
from mute_console.data.lanes.settings import LaneSettings
from mute_console.data.lanes.shapes import Pts, chaikin
from mute_console.errors import MuteError

log = logging.getLogger(__name__)


class GapRouter:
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
            cand = chaikin(cand, iters)
            if self.path_ok(cand):
                log.debug("gap %s: smoothed with tolerance %.0f m, %d Chaikin passes", name, tol, iters)
                return cand
        log.warning("gap %s: smoothed paths leave deep water; using the raw grid path", name)
        return raw


def offing_leg(lane_centre: Pts, offing_nm: float) -> Pts | None:
    """Straight leg of ``offing_nm`` continuing the last lane segment's heading (UTM m), or None."""
    if offing_nm <= 0:
        return None
    end = lane_centre[-1]
    heading = end - lane_centre[-2]
    heading = heading / np.hypot(*heading)
    n = max(2, int(np.ceil(offing_nm * METRES_PER_NM / 500.0)) + 1)
    steps = np.linspace(0.0, offing_nm * METRES_PER_NM, n)[1:]
    return end + steps[:, None] * heading[None, :]


def gap_corridor(path: Pts, half_width: float, coast: Coastline) -> BaseGeometry:
    line = LineString(path)
    buf = line.buffer(half_width)
    land = shapely.clip_by_rect(coast.land_utm, *buf.bounds)
    sea = buf.difference(land)
    parts = [g for g in getattr(sea, "geoms", [sea]) if g.intersects(line)]
    return shapely.union_all([*parts, line.buffer(25.0)])
