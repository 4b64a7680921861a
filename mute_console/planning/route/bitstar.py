"""Quiet route planning with OMPL BIT* on SE(2), minimising the exposure cost of :mod:`.raster`.

Set-up (as in MUTE-DSS): ``SE2StateSpace`` in a local metric frame anchored
at the start (x east, y north, m relative to the start's UTM position),
bounded by the corridor's bounding box plus ``margin_m``; the heading is
sampled but plays no part in the cost. A state is valid where the ship
floats with its under-keel clearance and lies in the lane corridor
(:class:`AllowedRegion`); a motion is valid when every sample along it, at
most ``resolution_m`` apart, is.

Objective: an ``OptimizationObjective`` subclass overriding ``motionCost``
(``length_weight`` x length + exact raster integral of r, m) and
``motionCostHeuristic`` ((``length_weight`` + min r) x straight-line
distance, admissible because the bilinear r never drops below its smallest
raster value). With ompl 2.0.1 a ``stateCost`` override of a
``StateCostIntegralObjective`` subclass is never called and
``setCostToGoHeuristic`` refuses Python callables, so neither is used; the
informed sampler then warns that there is no cost-to-go heuristic (silenced)
while BIT* itself orders and prunes with ``motionCostHeuristic``.

Sections. The outbound corridor is a 290 km ribbon filling ~8 % of its
bounding box, and First Narrows is ~350 m wide: one BIT* problem over the
whole box (``section_nm=None``) needed ~25 batches of 200 samples (~18 s on
a busy 2-core machine) before its first Vancouver -> JdF solution. With a
guide line (the lane centreline) the route is cut into **sections** of at most
``section_nm`` along it, joined at guide-line points; each section is its
own BIT* problem over the corridor within ``DEFAULT_WINDOW_M`` of its guide
piece, bounded by that part's bounding box (+ margin), in the same local
frame. Passages narrower than ``narrow_m`` (no lateral choice there) follow
the guide line, after checking it is navigable. ``section_nm=None`` (or no
guide line) plans one problem over the whole corridor box.

Termination and determinism: OMPL seeds every random generator created after
``RNG.setSeed``, so each section seeds first and then builds its space,
planner and samplers. A section stops when it has an exact solution and
``batches`` complete batches (reproducible), or when the time left of
``time_budget_s`` falls to ``MIN_SECTION_S`` per BIT* section still to plan
(not reproducible; :attr:`RoutePlan.budget_limited` is then True). Every
section gets at least ``MIN_SECTION_S``, so a spent budget can overrun by
that much per section. Without an exact solution in time :func:`plan_route`
raises :class:`MuteError` (no silent centreline fallback).

The joined path is then shortened deterministically (greedy shortcuts that
keep validity and never raise the cost) and every final segment is re-checked
with the environment's own ``navigable_xy`` and corridor polygon.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
import shapely
import shapely.ops
from numpy.typing import ArrayLike, NDArray

from mute_console.data.geo import METRES_PER_NM as NM_M
from mute_console.data.geo import polyline_length_m, segment_lengths_m
from mute_console.errors import MuteError
from mute_console.planning.route.raster import CostRaster
from mute_console.planning.route.region import AllowedRegion, RouteEnvironment

DEFAULT_LENGTH_WEIGHT = 0.5
"""lambda: cost per metre of track on top of the exposure density r (dimensionless)."""
DEFAULT_BATCHES = 2
"""Complete BIT* batches per section before a (reproducible) stop (more if no solution yet)."""
DEFAULT_SAMPLES_PER_BATCH = 200
"""BIT* samples per batch (uniform in the section's bounding box; many fall outside the corridor)."""
DEFAULT_RESOLUTION_M = 50.0
"""Spacing (m) of the validity samples along a motion (the bathymetry cells are 200 m)."""
DEFAULT_MARGIN_M = 2000.0
"""Margin (m) added around the corridor's bounding box for the SE(2) bounds."""
log = logging.getLogger(__name__)

DEFAULT_SECTION_NM = 30.0
"""Longest BIT* section along the guide line (NM)."""
DEFAULT_WINDOW_M = 8_000.0
"""A section's BIT* sees only the corridor within this distance (m) of its guide piece."""
DEFAULT_NARROW_M = 1500.0
"""Allowed width (m) across the guide line below which the route follows the guide line."""
DEFAULT_NARROW_PAD_M = 1000.0
"""Guide-following pieces extend this far (m) beyond each narrow passage."""
MIN_SECTION_S = 0.5
"""Time (s) kept back for each later BIT* section, and the least any section gets."""
RETRY_SECTION_S = 5.0
"""Extra time (s) a section that found no exact route in its share of the budget gets, once."""
DEFAULT_SHORTCUT_WINDOW = 12
"""Shortcuts try to skip at most this many vertices at a time."""

HEURISTIC_SHRINK = 1.0 - 1e-9
"""Factor on the admissible heuristic so rounding never lifts it above the true motion cost."""

SegmentCost = Callable[[float, float, float, float], float]
"""Cost (m) of the straight segment (x1, y1) -> (x2, y2), UTM m."""


@dataclass(frozen=True)
class RoutePlan:
    """A planned route (UTM m) and how it was found."""

    waypoints_xy_m: NDArray[np.float64]
    """Route vertices, departure to destination (UTM 10N m), (n, 2)."""
    cost: float
    """J = length_weight x length + integral of r along the route (m)."""
    exposure: float
    """Integral of the exposure density r along the route (m)."""
    length_weight: float
    planner: str
    """'BIT*' or 'fixed' (the baseline track, not planned)."""
    status: str
    """OMPL planner status, or why no planner ran."""
    solve_time_s: float
    """Wall time of the BIT* solve (s); 0 for a fixed route."""
    iterations: int | None = None
    batches: int | None = None
    budget_limited: bool = False
    """True when the time budget, not ``batches``, ended the search (result not reproducible)."""
    seed: int | None = None
    time_budget_s: float | None = None
    raw_waypoints_xy_m: NDArray[np.float64] | None = None
    """BIT*'s path before shortcutting (UTM m)."""
    raw_cost: float | None = None
    motion_cost_calls: int = 0
    motion_checks: int = 0
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def length_m(self) -> float:
        """Route length (m)."""
        return polyline_length_m(self.waypoints_xy_m)

    @property
    def length_nm(self) -> float:
        """Route length (NM)."""
        return self.length_m / NM_M

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (no waypoint arrays)."""
        return {
            "planner": self.planner,
            "status": self.status,
            "length_nm": self.length_nm,
            "cost_m": self.cost,
            "exposure_m": self.exposure,
            "length_weight": self.length_weight,
            "n_waypoints": int(self.waypoints_xy_m.shape[0]),
            "solve_time_s": self.solve_time_s,
            "iterations": self.iterations,
            "batches": self.batches,
            "budget_limited": self.budget_limited,
            "seed": self.seed,
            "time_budget_s": self.time_budget_s,
            "raw_cost_m": self.raw_cost,
            "motion_cost_calls": self.motion_cost_calls,
            "motion_checks": self.motion_checks,
            **self.info,
        }


class ExposureObjective(ob.OptimizationObjective):
    """Cost of a straight motion: ``length_weight`` x length + exact raster integral of r (m).

    States are in the local frame; ``origin_xy`` (UTM m) converts them back.
    ``calls`` counts ``motionCost`` evaluations (a check that OMPL really calls it).
    """

    def __init__(
        self,
        si: ob.SpaceInformation,
        raster: CostRaster,
        length_weight: float,
        origin_xy: tuple[float, float],
    ) -> None:
        super().__init__(si)
        self.raster = raster
        self.length_weight = float(length_weight)
        self.ox, self.oy = float(origin_xy[0]), float(origin_xy[1])
        self.heuristic_weight = self.length_weight + float(raster.values.min())
        self.calls = 0
        self.min_cost = math.inf

    def segment_cost(self, x1: float, y1: float, x2: float, y2: float) -> float:
        """Cost (m) of the segment between two UTM points (m)."""
        return segment_cost(self.raster, self.length_weight, x1, y1, x2, y2)

    def motionCost(self, s1: ob.State, s2: ob.State) -> ob.Cost:  # noqa: N802 (OMPL override)
        self.calls += 1
        x1, y1, x2, y2 = s1.getX(), s1.getY(), s2.getX(), s2.getY()
        c = self.length_weight * math.hypot(x2 - x1, y2 - y1) + self.raster.segment_integral(
            x1 + self.ox, y1 + self.oy, x2 + self.ox, y2 + self.oy
        )
        self.min_cost = min(self.min_cost, c)
        return ob.Cost(c)

    def motionCostHeuristic(self, s1: ob.State, s2: ob.State) -> ob.Cost:  # noqa: N802
        """(length_weight + min r) x distance, shrunk by 1e-9: a strict lower bound of ``motionCost``.

        The bilinear r never drops below min r; the shrink keeps rounding from
        making the heuristic exceed the cost (BIT* crashes on that in ompl 2.0.1).
        """
        d = math.hypot(s2.getX() - s1.getX(), s2.getY() - s1.getY())
        return ob.Cost(self.heuristic_weight * d * HEURISTIC_SHRINK)


class RegionMotionValidator(ob.MotionValidator):
    """A motion is valid when samples at most ``step_m`` apart (ends included) are all allowed."""

    def __init__(
        self, si: ob.SpaceInformation, region: AllowedRegion, origin_xy: tuple[float, float], step_m: float
    ) -> None:
        super().__init__(si)
        self.region = region
        self.ox, self.oy = float(origin_xy[0]), float(origin_xy[1])
        self.step_m = float(step_m)
        self.checks = 0

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL override)
        self.checks += 1
        return self.region.segment_ok(
            s1.getX() + self.ox, s1.getY() + self.oy, s2.getX() + self.ox, s2.getY() + self.oy, self.step_m
        )


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generators for everything created afterwards (OMPL needs a seed > 0: seed + 1 is used)."""
    previous = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs an error when seeds were drawn before; the reseed still applies
    try:
        ou.RNG.setSeed(int(seed) % 2_147_483_646 + 1)
    finally:
        ou.setLogLevel(previous)


def segment_cost(
    raster: CostRaster, length_weight: float, x1: float, y1: float, x2: float, y2: float
) -> float:
    """J of one straight segment: ``length_weight`` x length + integral of r (m); UTM m in."""
    return length_weight * math.hypot(x2 - x1, y2 - y1) + raster.segment_integral(x1, y1, x2, y2)


def polyline_cost(xy: ArrayLike, cost: SegmentCost) -> float:
    """Sum of ``cost`` over the segments of a polyline (n, 2) (m)."""
    p = np.asarray(xy, dtype=float)
    return float(sum(cost(*p[i], *p[i + 1]) for i in range(p.shape[0] - 1)))


def shortcut_path(
    xy: ArrayLike,
    cost: SegmentCost,
    region: AllowedRegion,
    step_m: float,
    window: int = DEFAULT_SHORTCUT_WINDOW,
) -> NDArray[np.float64]:
    """Greedy shortcuts: from each kept vertex jump to the furthest vertex (at most ``window`` ahead)
    whose direct segment is allowed and costs no more than the path it replaces; repeat until stable."""
    pts = np.asarray(xy, dtype=float)
    while pts.shape[0] > 2:
        n = pts.shape[0]
        along = np.concatenate([[0.0], np.cumsum([cost(*pts[k], *pts[k + 1]) for k in range(n - 1)])])
        keep = [0]
        i = 0
        while i < n - 1:
            nxt = i + 1
            for j in range(min(n - 1, i + window), i + 1, -1):
                replaced = along[j] - along[i]
                if cost(*pts[i], *pts[j]) <= replaced * (1.0 + 1e-12) and region.segment_ok(
                    pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1], step_m
                ):
                    nxt = j
                    break
            keep.append(nxt)
            i = nxt
        if len(keep) == n:
            break
        pts = pts[keep]
    return pts


@dataclass(frozen=True)
class _Section:
    """One leg of the route: planned by BIT* (``fixed=False``) or following the guide line."""

    xy: NDArray[np.float64]
    """Start and end point (free) or the guide polyline to follow (fixed), UTM m."""
    fixed: bool
    s0_m: float
    s1_m: float


def narrow_intervals(
    guide: shapely.LineString,
    region: AllowedRegion,
    s0_m: float,
    s1_m: float,
    narrow_m: float,
    step_m: float = 250.0,
) -> list[tuple[float, float]]:
    """Along-guide intervals (m) within [s0, s1] where the allowed water is narrower than ``narrow_m`` (m).

    The width at a station is the allowed run (50 m probes along the normal,
    within +-``narrow_m``) that contains the guide point; 0 when the guide
    point itself is not allowed.
    """
    n = max(math.ceil((s1_m - s0_m) / step_m), 1)
    s = np.linspace(s0_m, s1_m, n + 1)
    p = shapely.get_coordinates(shapely.line_interpolate_point(guide, s))
    ahead = shapely.get_coordinates(shapely.line_interpolate_point(guide, np.minimum(s + 25.0, guide.length)))
    behind = shapely.get_coordinates(shapely.line_interpolate_point(guide, np.maximum(s - 25.0, 0.0)))
    tangent = ahead - behind
    tangent /= np.maximum(np.hypot(*tangent.T), 1e-9)[:, None]
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    offsets = np.arange(-narrow_m, narrow_m + 1.0, 50.0)
    px = p[:, 0:1] + offsets[None, :] * normal[:, 0:1]
    py = p[:, 1:2] + offsets[None, :] * normal[:, 1:2]
    ok = region.contains_xy(px.ravel(), py.ravel()).reshape(px.shape)
    c = int(np.argmin(np.abs(offsets)))
    narrow = np.zeros(s.size, dtype=bool)
    for i in range(s.size):
        if not ok[i, c]:
            narrow[i] = True
            continue
        bad_left = np.flatnonzero(~ok[i, :c])
        bad_right = np.flatnonzero(~ok[i, c + 1 :])
        left = offsets[bad_left[-1] + 1] if bad_left.size else offsets[0]
        right = offsets[c + 1 + bad_right[0] - 1] if bad_right.size else offsets[-1]
        narrow[i] = right - left < narrow_m
    out: list[tuple[float, float]] = []
    i = 0
    while i < s.size:
        if narrow[i]:
            j = i
            while j + 1 < s.size and narrow[j + 1]:
                j += 1
            out.append((float(s[max(i - 1, 0)]), float(s[min(j + 1, s.size - 1)])))
            i = j + 1
        else:
            i += 1
    return out


def _guide_piece(guide: shapely.LineString, s0: float, s1: float) -> NDArray[np.float64]:
    """Guide polyline from along-distance s0 to s1 (m), UTM m (n >= 2 points)."""
    return shapely.get_coordinates(shapely.ops.substring(guide, s0, s1)).reshape(-1, 2)


def split_sections(
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    guide_xy: NDArray[np.float64] | None,
    region: AllowedRegion,
    section_m: float | None,
    narrow_m: float,
    narrow_pad_m: float,
) -> tuple[list[_Section], shapely.LineString | None]:
    """Cut start -> goal into BIT* sections of at most ``section_m`` (m) along the guide line, and
    fixed pieces following the guide line through passages narrower than ``narrow_m`` (m).

    Returns the sections and the guide line they refer to (reversed when the
    goal lies upstream of the start), or one section and ``None`` without a guide.
    """
    if guide_xy is None or section_m is None:
        return [_Section(np.vstack([start, goal]), False, 0.0, 0.0)], None
    guide = shapely.LineString(guide_xy)
    sa = float(shapely.line_locate_point(guide, shapely.Point(start)))
    sb = float(shapely.line_locate_point(guide, shapely.Point(goal)))
    if sb < sa:  # plan against the guide's direction: reverse it
        guide = shapely.LineString(np.asarray(guide_xy, dtype=float)[::-1])
        sa, sb = guide.length - sa, guide.length - sb
    fixed: list[list[float]] = []
    for a, b in narrow_intervals(guide, region, sa, sb, narrow_m):
        a, b = max(a - narrow_pad_m, sa), min(b + narrow_pad_m, sb)
        if fixed and a <= fixed[-1][1]:
            fixed[-1][1] = max(fixed[-1][1], b)
        else:
            fixed.append([a, b])
    sections: list[_Section] = []
    cursor, here = sa, start
    for a, b in [*fixed, [sb, sb]]:
        if a - cursor > 1.0:
            n = max(math.ceil((a - cursor) / section_m), 1)
            edges = np.linspace(cursor, a, n + 1)
            for k in range(n):
                end = (
                    goal
                    if (edges[k + 1] >= sb - 1e-6)
                    else shapely.get_coordinates(shapely.line_interpolate_point(guide, edges[k + 1]))[0]
                )
                sections.append(_Section(np.vstack([here, end]), False, float(edges[k]), float(edges[k + 1])))
                here = end
        if b - a > 1.0:
            piece = _guide_piece(guide, a, b)
            end = goal if b >= sb - 1e-6 else piece[-1]
            pts = np.vstack([here, piece[1:-1], end])
            sections.append(_Section(pts, True, float(a), float(b)))
            here = end
        cursor = max(cursor, b)
    if not sections:
        sections.append(_Section(np.vstack([start, goal]), False, sa, sb))
    return sections, guide


@dataclass
class _Solve:
    path_xy: NDArray[np.float64]
    status: str
    exact: bool
    solve_s: float
    iterations: int
    batches: int
    budget_limited: bool
    best_cost: float
    motion_cost_calls: int
    motion_checks: int
    min_motion_cost: float
    bounds: tuple[float, float, float, float]


def _section_bounds(
    a: NDArray[np.float64], b: NDArray[np.float64], region: AllowedRegion, margin_m: float
) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) (UTM m): bounding box of the corridor and both ends, + ``margin_m``."""
    bx0, by0, bx1, by1 = region.corridor.bounds
    return (
        min(bx0, a[0], b[0]) - margin_m,
        max(bx1, a[0], b[0]) + margin_m,
        min(by0, a[1], b[1]) - margin_m,
        max(by1, a[1], b[1]) + margin_m,
    )


def _solve_bitstar(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    region: AllowedRegion,
    raster: CostRaster,
    length_weight: float,
    bounds_utm: tuple[float, float, float, float],
    origin: tuple[float, float],
    deadline: float,
    seed: int,
    batches: int | None,
    samples_per_batch: int,
    resolution_m: float,
) -> _Solve:
    """One BIT* problem a -> b (UTM m) in the frame at ``origin``; stops at ``deadline`` (perf_counter, s)."""
    seed_ompl(seed)
    log_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_ERROR)  # silence the expected "no cost-to-go heuristic" warning
    try:
        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, bounds_utm[0] - origin[0])
        bounds.setHigh(0, bounds_utm[1] - origin[0])
        bounds.setLow(1, bounds_utm[2] - origin[1])
        bounds.setHigh(1, bounds_utm[3] - origin[1])
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        ox, oy = origin
        si.setStateValidityChecker(lambda s: region.contains_point(s.getX() + ox, s.getY() + oy))
        validator = RegionMotionValidator(si, region, origin, resolution_m)
        si.setMotionValidator(validator)
        si.setup()
        objective = ExposureObjective(si, raster, length_weight, origin)
        states = []
        for p in (a, b):
            st = space.allocState()
            st.setX(float(p[0] - ox))
            st.setY(float(p[1] - oy))
            st.setYaw(0.0)
            states.append(st)
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(states[0], states[1])
        pdef.setOptimizationObjective(objective)
        planner = og.BITstar(si)
        planner.setSamplesPerBatch(int(samples_per_batch))
        planner.setProblemDefinition(pdef)
        planner.setup()
        limit = -1 if batches is None else int(batches)
        by_batches = [False]

        def done() -> bool:
            # BIT* starts batch k+1 once batch k is exhausted, so numBatches() > limit means `limit`
            # complete batches. pdef.hasExactSolution() stays False until solve() returns; bestCost() is live.
            if limit >= 0 and planner.numBatches() > limit and math.isfinite(planner.bestCost().value()):
                by_batches[0] = True
                return True
            return time.perf_counter() >= deadline

        t0 = time.perf_counter()
        status = planner.solve(ob.PlannerTerminationCondition(done))
        solve_s = time.perf_counter() - t0
    finally:
        ou.setLogLevel(log_level)
    exact = bool(pdef.hasExactSolution())
    path_xy = np.vstack([a, b])
    if exact:
        path = pdef.getSolutionPath()
        path_xy = np.array(
            [
                [path.getState(i).getX() + ox, path.getState(i).getY() + oy]
                for i in range(path.getStateCount())
            ]
        )
        path_xy[0], path_xy[-1] = a, b
    return _Solve(
        path_xy=path_xy,
        status=status.asString(),
        exact=exact,
        solve_s=solve_s,
        iterations=int(planner.numIterations()),
        batches=int(planner.numBatches()),
        budget_limited=not (by_batches[0] and exact),
        best_cost=float(planner.bestCost().value()),
        motion_cost_calls=objective.calls,
        motion_checks=validator.checks,
        min_motion_cost=objective.min_cost,
        bounds=bounds_utm,
    )


def plan_route(
    start_xy: ArrayLike,
    goal_xy: ArrayLike,
    env: RouteEnvironment,
    cost_raster: CostRaster,
    draft_m: float,
    ukc_m: float,
    time_budget_s: float = 10.0,
    seed: int = 0,
    length_weight: float = DEFAULT_LENGTH_WEIGHT,
    *,
    batches: int | None = DEFAULT_BATCHES,
    samples_per_batch: int = DEFAULT_SAMPLES_PER_BATCH,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    margin_m: float = DEFAULT_MARGIN_M,
    section_nm: float | None = DEFAULT_SECTION_NM,
    narrow_m: float = DEFAULT_NARROW_M,
    guide_xy: ArrayLike | None = None,
    simplify: bool = True,
) -> RoutePlan:
    """BIT* route from ``start_xy`` to ``goal_xy`` (UTM m) minimising J (m) within ``time_budget_s`` (s).

    ``guide_xy`` (UTM m polyline) defaults to the environment's lane
    centreline when it has one; with it and ``section_nm`` (NM) the route is
    planned in sections (module docstring). ``batches`` is per section;
    ``None`` uses the whole budget (anytime, not reproducible). Raises
    :class:`MuteError` when an endpoint is not allowed, a narrow passage's
    guide line is not navigable, or a section has no exact solution in time.
    """
    if not time_budget_s > 0:
        raise MuteError(f"route time budget must be > 0 s; got {time_budget_s}")
    if not length_weight > 0:
        raise MuteError(f"route length_weight must be > 0; got {length_weight}")
    if not resolution_m > 0:
        raise MuteError(f"route motion-check resolution must be > 0 m; got {resolution_m}")
    t_start = time.perf_counter()
    start = np.asarray(start_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    region = AllowedRegion(env, draft_m, ukc_m)
    need = float(draft_m) + float(ukc_m)
    for name, p in (("start", start), ("goal", goal)):
        if not region.contains_point(*p):
            raise MuteError(
                f"route {name} ({p[0]:.0f}, {p[1]:.0f}) UTM m is not navigable water (depth >= {need:.1f} m) "
                "inside the lane corridor"
            )
    centreline = getattr(env, "centreline", None)
    if guide_xy is None and centreline is not None:
        guide_xy = centreline.xy
    guide = None if guide_xy is None else np.asarray(guide_xy, dtype=float)
    section_m = None if section_nm is None else float(section_nm) * NM_M
    sections, guide_line = split_sections(
        start, goal, guide, region, section_m, narrow_m, DEFAULT_NARROW_PAD_M
    )
    origin = (float(start[0]), float(start[1]))

    def cost(x1: float, y1: float, x2: float, y2: float) -> float:
        return segment_cost(cost_raster, length_weight, x1, y1, x2, y2)

    budget_end = t_start + float(time_budget_s)
    pieces: list[NDArray[np.float64]] = []
    solves: list[_Solve] = []
    for k_sec, sec in enumerate(sections):
        if sec.fixed:
            for k in range(sec.xy.shape[0] - 1):
                if not region.segment_ok(
                    sec.xy[k, 0], sec.xy[k, 1], sec.xy[k + 1, 0], sec.xy[k + 1, 1], resolution_m
                ):
                    raise MuteError(
                        f"the lane centreline through the narrow passage at {sec.s0_m / NM_M:.1f}-"
                        f"{sec.s1_m / NM_M:.1f} NM is not navigable for draft + clearance {need:.1f} m"
                    )
            pieces.append(sec.xy)
            continue
        a, b = sec.xy[0], sec.xy[-1]
        now = time.perf_counter()
        later = sum(1 for nxt in sections[k_sec + 1 :] if not nxt.fixed)
        deadline = max(budget_end - later * MIN_SECTION_S, now + MIN_SECTION_S)
        sec_region = region
        if guide_line is not None:
            piece = shapely.LineString(_guide_piece(guide_line, sec.s0_m, sec.s1_m))
            sec_region = region.restricted(shapely.buffer(piece, DEFAULT_WINDOW_M))
            if not (sec_region.contains_point(*a) and sec_region.contains_point(*b)):
                sec_region = region
        sol = _solve_bitstar(
            a, b, sec_region, cost_raster, length_weight, _section_bounds(a, b, sec_region, margin_m),
            origin, deadline, seed, batches, samples_per_batch, resolution_m,
        )  # fmt: skip
        if not sol.exact:  # a loaded machine can starve a late section: one retry with its own time
            log.warning(
                "BIT* section %d had no exact route after %.1f s; retrying with %.0f s more",
                k_sec, sol.solve_s, RETRY_SECTION_S,
            )  # fmt: skip
            sol = _solve_bitstar(
                a, b, sec_region, cost_raster, length_weight, _section_bounds(a, b, sec_region, margin_m),
                origin, time.perf_counter() + RETRY_SECTION_S, seed, batches, samples_per_batch,
                resolution_m,
            )  # fmt: skip
        solves.append(sol)
        if not sol.exact:
            where = (
                f" (lane section {sec.s0_m / NM_M:.1f}-{sec.s1_m / NM_M:.1f} NM)" if len(sections) > 1 else ""
            )
            raise MuteError(
                f"BIT* found no route from ({a[0]:.0f}, {a[1]:.0f}) to ({b[0]:.0f}, {b[1]:.0f}) UTM m{where} "
                f"in {sol.solve_s:.1f} s of a {time_budget_s:g} s budget ({sol.batches} batches, status: "
                f"{sol.status}); raise the route time budget"
            )
        pieces.append(sol.path_xy)
    raw = np.vstack([pieces[0], *(p[1:] for p in pieces[1:])])
    raw = raw[np.concatenate([[True], segment_lengths_m(raw) > 1e-6])]
    raw[-1] = goal
    raw_cost = polyline_cost(raw, cost)
    xy = shortcut_path(raw, cost, region, resolution_m) if simplify else raw
    for k in range(xy.shape[0] - 1):
        if not region.reference_segment_ok(xy[k, 0], xy[k, 1], xy[k + 1, 0], xy[k + 1, 1], resolution_m):
            raise MuteError(
                f"planned route segment {k} ({xy[k][0]:.0f}, {xy[k][1]:.0f}) -> ({xy[k + 1][0]:.0f}, "
                f"{xy[k + 1][1]:.0f}) UTM m leaves navigable water or the corridor (planner bug)"
            )
    exposure = cost_raster.path_integral(xy)
    length_m = polyline_length_m(xy)
    return RoutePlan(
        waypoints_xy_m=xy,
        cost=length_weight * length_m + exposure,
        exposure=exposure,
        length_weight=float(length_weight),
        planner="BIT*",
        status="Exact solution" if solves else "guide line only (all sections narrow)",
        solve_time_s=float(sum(sol.solve_s for sol in solves)),
        iterations=sum(sol.iterations for sol in solves),
        batches=sum(sol.batches for sol in solves),
        budget_limited=any(sol.budget_limited for sol in solves),
        seed=int(seed),
        time_budget_s=float(time_budget_s),
        raw_waypoints_xy_m=raw,
        raw_cost=raw_cost,
        motion_cost_calls=sum(sol.motion_cost_calls for sol in solves),
        motion_checks=sum(sol.motion_checks for sol in solves),
        info={
            "sections": [
                {"s0_nm": sec.s0_m / NM_M, "s1_nm": sec.s1_m / NM_M, "fixed": sec.fixed} for sec in sections
            ],
            "section_solves": [
                {
                    "status": sol.status,
                    "solve_s": sol.solve_s,
                    "batches": sol.batches,
                    "iterations": sol.iterations,
                    "budget_limited": sol.budget_limited,
                    "best_cost_m": sol.best_cost,
                    "bounds_utm_m": list(sol.bounds),
                }
                for sol in solves
            ],
            "min_motion_cost_m": min((sol.min_motion_cost for sol in solves), default=math.inf),
            "samples_per_batch": int(samples_per_batch),
            "batches_per_section": batches,
            "resolution_m": float(resolution_m),
            "origin_utm_m": list(origin),
            "total_s": time.perf_counter() - t_start,
        },
    )
