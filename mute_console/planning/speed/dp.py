"""Exact dynamic programming over (leg, distance travelled), with majorise-minimise for several whales.

Lattice. The route length ``l`` is cut into ``N`` equal cells of ``ds = l / N``
(m): the problem's table grid step divided by the smallest integer that makes
``ds <= speed_step_kn * dt``, so the speeds a leg can choose, ``v_j = j ds / dt``
for integer ``j`` within the speed bounds, form a grid of at most
``speed_step_kn`` (default 0.1 kn) and every table node is a lattice point. The state after leg ``i``
is the cell reached, ``c_i``; ``c_0 = 0`` and the DP forces ``c_n = N``, so the
TDT equals the route length exactly. The cost of leg ``i`` from cell ``c``
with step ``j`` is the whale energy of that leg from the problem's own tables
(same substeps and interpolation as :meth:`SpeedProblem.energy`), so a DP
solution evaluates to the same J_s in the DP and in the objective.

One whale: ``SEL = 10 log10(E / 1 h)`` is monotone in the total energy
``E = sum_i E_i``, which is additive over legs, so one backward pass gives the
exact optimum over the lattice.

Several whales: ``J_s = (10 / W) sum_w log10 E_w`` is a sum of concave
functions of the energies. Majorise-minimise: at the current speeds ``x_t``,
``log E_w <= log E_w(x_t) + E_w / E_w(x_t) - 1``, so minimising the weighted
energy ``sum_w E_w / E_w(x_t)`` (one DP pass, weights ``1 / E_w(x_t)``) can only
lower J_s; iterating converges monotonically to a stationary point on the
lattice (a local optimum; :class:`DPSettings.init` picks the start). The
iterations and the J_s history are reported.

Polish (default on): the lattice optimum is refined continuously by
:func:`~mute_console.planning.speed.local.polish_speeds` (projected gradient
on the same tables), which removes the speed-grid error; the lattice J_s is
kept in ``info["j_s_lattice_db"]``.

Operational constraints (:mod:`.constraints`: rate, speed orders, minimum time
between orders, maximum number of orders). The state grows to
``(cell, previous step, orders used, mode)`` with ``mode`` the legs held at the
settled speed (1 .. ceil(T / dt), capped) or "the speed rose / fell at the last
boundary" (an order running, which a further change the same way continues):
:func:`_constrained_step` is one backward step over it. Every limit is met
exactly on the lattice (the rate as the largest whole number of lattice steps
within ``a dt``), so each pass is the exact
lattice optimum of its weighted energy; the majorise-minimise loop is
unchanged. The dimensions that no limit needs are dropped (no order limit: no
count; no hold and no count: no mode). The lattice step defaults to
``DPSettings.constrained_speed_step_kn`` (0.25 kn) and the continuous polish,
which would break the orders, is skipped.

Coarse to fine (several whales, no operational limits, no warm start): the majorise-minimise
first converges on a lattice ``DPSettings.coarse_factor`` (3) times coarser in
speed, then continues on the fine lattice from those speeds; each fine pass is
still the exact fine-lattice optimum of its weights, and the loop stops by the
same rule, so only the number of fine passes changes (``info["coarse_passes"]``).
A warm start (``initial``, e.g. a what-if from the plan on screen) is already near a fine-lattice
answer and starts on the fine lattice.

Progress and cancel: ``on_progress(iteration)`` is told each majorise-minimise
pass (:class:`MMIteration`); ``cancelled()`` is asked before every leg of every
backward pass, and when true the run stops within one leg's work and returns
the best speeds found so far (``info["termination"] == "cancelled"``, no polish).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal

import numba as nb
import numpy as np
from numpy.typing import NDArray

from mute_console.errors import MuteError
from mute_console.planning.speed.local import polish_speeds
from mute_console.planning.speed.problem import SpeedProblem
from mute_console.planning.speed.result import MMIteration, SpeedResult, make_result
from mute_console.voyage import KN_M_S

CancelFn = Callable[[], bool]
ProgressFn = Callable[[MMIteration], None]


class DPCancelled(Exception):
    """Raised inside a DP pass when its ``cancelled()`` turns true."""


def _check(cancelled: CancelFn | None) -> None:
    if cancelled is not None and cancelled():
        raise DPCancelled


@dataclass(frozen=True)
class DPSettings:
    """DP settings."""

    speed_step_kn: float = 0.1
    """Finest speed step the lattice must resolve (kn); sets the distance cell ds <= step * dt."""
    max_iterations: int = 50
    """Majorise-minimise passes at most (one whale: one pass)."""
    tol_db: float = 1e-5
    """Stop when J_s improves by less than this (dB)."""
    init: Literal["constant", "uniform", "best"] = "constant"
    """MM start: weights 1/E_w at constant speed, equal weights (total energy), or both, keeping the best."""
    polish: bool = True
    """Refine the lattice optimum continuously (:func:`~.local.polish_speeds`); reported separately."""
    constrained_speed_step_kn: float = 0.25
    """Lattice speed step under operational constraints (kn): the state is larger, so coarser."""
    coarse_factor: int = 3
    """Several whales, no operational limits: the majorise-minimise first converges on a lattice this
    many times coarser (about factor^2 less work per pass), then continues on the fine lattice from
    there (usually two fine passes instead of four to seven); 1: fine passes only."""

    def __post_init__(self) -> None:
        if not self.speed_step_kn > 0 or self.max_iterations < 1 or self.coarse_factor < 1:
            raise MuteError("DP needs speed_step_kn > 0, max_iterations >= 1 and coarse_factor >= 1")


@dataclass(frozen=True)
class Lattice:
    """The DP's distance lattice and speed steps (cells of ``cell_m``, ``refine`` per table grid step)."""

    n_cells: int
    cell_m: float
    """ds (m)."""
    refine: int
    """Lattice cells per table grid step (integer, so table nodes are lattice points)."""
    step_min: int
    step_max: int
    """Cells per leg at the speed bounds."""
    speed_step_kn: float
    """Speed resolution ds / dt (kn)."""

    def speeds_kn(self, steps: NDArray[np.int_], dt_s: float) -> NDArray[np.float64]:
        return np.asarray(steps, dtype=float) * self.cell_m / dt_s / KN_M_S


def make_lattice(problem: SpeedProblem, speed_step_kn: float = 0.1) -> Lattice:
    """The lattice for ``problem`` with a speed resolution of at most ``speed_step_kn`` (kn).

    The cell is the problem's table grid step divided by an integer, so every
    table node is a lattice point and the exposure between lattice points is
    the same piecewise-linear function the objective interpolates.
    """
    dt = problem.dt_s
    refine = max(1, math.ceil(problem.grid_step_m / (speed_step_kn * KN_M_S * dt) - 1e-9))
    n_cells = refine * problem.n_grid
    ds = problem.grid_step_m / refine
    jmin = math.ceil(problem.speed_min_kn * KN_M_S * dt / ds - 1e-9)
    jmax = math.floor(problem.speed_max_kn * KN_M_S * dt / ds + 1e-9)
    n = problem.n_legs
    if jmin > jmax or not n * jmin <= n_cells <= n * jmax:
        raise MuteError(
            f"the DP lattice (ds = {ds:.1f} m, {ds / dt / KN_M_S:.3f} kn per step) cannot reach the route "
            f"length within the speed bounds; use a smaller speed_step_kn"
        )
    return Lattice(n_cells, ds, refine, jmin, jmax, ds / dt / KN_M_S)


def _reachable(lat: Lattice, n_legs: int, i: int) -> tuple[int, int]:
    lo = max(i * lat.step_min, lat.n_cells - (n_legs - i) * lat.step_max)
    hi = min(i * lat.step_max, lat.n_cells - (n_legs - i) * lat.step_min)
    return lo, hi


def leg_costs(
    problem: SpeedProblem, lat: Lattice, table: NDArray[np.float64], leg: int, lo: int, hi: int
) -> NDArray[np.float64]:
    """Energy of leg ``leg`` from cells ``lo..hi`` for every step (uPa^2 s), (hi - lo + 1, n_steps).

    ``table`` is a (weighted) power table (m, window) (uPa^2 at v = v_c). The
    table is first resampled at the lattice points (exact: table nodes are
    lattice points); a sample at ``c + f_k j`` cells then interpolates between
    lattice points ``c + floor(f_k j)`` and the next, with a fraction that
    depends on ``(k, j)`` only, so each (substep, step) pair adds a shifted
    contiguous slice of the resampled row for all cells at once.
    """
    fine, o, fr, factor = _leg_lattice(problem, lat, table, leg, lo, hi)
    K, n_rows = problem.substeps, hi - lo + 1
    steps = np.arange(lat.step_min, lat.step_max + 1)
    delta = np.diff(fine, axis=1)
    acc = np.zeros((steps.size, n_rows))  # (step, cell): contiguous rows for the shifted slices
    for k in range(K):
        fk, dk = fine[k], delta[k]
        for j in range(steps.size):
            start = o[k, j]
            row = acc[j]
            row += fk[start : start + n_rows]
            if fr[k, j] > 0.0:
                row += fr[k, j] * dk[start : start + n_rows]
    return (acc * factor[:, None]).T


def _step_offsets(
    problem: SpeedProblem, lat: Lattice
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """The (substep, step) lattice offsets (K, A) and lerp fractions (K, A), and the per-step factor
    (v / v_c)^6 dt / K (A,): the same for every leg."""
    K = problem.substeps
    steps = np.arange(lat.step_min, lat.step_max + 1)
    offset = problem.frac[:, None] * steps[None, :]  # (K, A) cells
    o = np.floor(offset + 1e-12).astype(np.intp)
    fr = np.clip(offset - o, 0.0, 1.0)
    speeds = lat.speeds_kn(steps, problem.dt_s)
    factor = (speeds / problem.v_ref_kn) ** problem.speed_exponent * (problem.dt_s / K)
    return o, fr, factor


def _leg_lattice(
    problem: SpeedProblem,
    lat: Lattice,
    table: NDArray[np.float64],
    leg: int,
    lo: int,
    hi: int,
    offsets: tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Leg ``leg``'s table rows resampled at lattice points ``lo..`` (K, Lx), and
    :func:`_step_offsets` (``offsets``, if already computed)."""
    K = problem.substeps
    o, fr, factor = offsets if offsets is not None else _step_offsets(problem, lat)
    rows = leg * K + np.arange(K)
    span = int(o.max()) + 2
    fine = np.empty((K, hi + span - lo))  # lattice points lo .. hi + span - 1
    _resample_rows(table, leg * K, problem.window_start[rows], lo, lat.refine, fine)
    return fine, o, fr, factor


@nb.njit(cache=True)
def _resample_rows(
    table: NDArray[np.float64],
    row0: int,
    first: NDArray[np.intp],
    lo: int,
    refine: int,
    fine: NDArray[np.float64],
) -> None:
    """Rows ``row0 .. row0 + K - 1`` of ``table`` (m, window), whose first nodes are ``first`` (K,),
    linearly interpolated at lattice points ``lo, lo + 1, ...`` (``refine`` per node) into ``fine``
    (K, Lx); lattice points outside a row's window take its end values."""
    n_k, n_x = fine.shape
    window = table.shape[1]
    for k in range(n_k):
        row = table[row0 + k]
        start = first[k]
        out = fine[k]
        for x in range(n_x):
            u = (lo + x) / refine - start  # table coordinate
            u = min(max(u, 0.0), window - 1.0)
            i0 = min(int(u), window - 2)
            t0 = row[i0]
            out[x] = t0 + (row[i0 + 1] - t0) * (u - i0)


_MIN_CELL_BLOCK = 256
"""Fewest cells per block of a parallel backward step (each cell is computed on its own: blocks only
split the work, two per thread)."""


@nb.njit(cache=True, fastmath=True)
def _leg_step_block(
    fine: NDArray[np.float64],
    o: NDArray[np.intp],
    fr: NDArray[np.float64],
    factor: NDArray[np.float64],
    first_next: int,
    value: NDArray[np.float64],
    best: NDArray[np.intp],
    out: NDArray[np.float64],
    lo: int,
    hi: int,
    acc: NDArray[np.float64],
) -> None:
    """:func:`_leg_step` for cells ``lo .. hi - 1`` (``acc``: scratch of at least ``hi - lo``)."""
    n_k, n_steps = o.shape
    n_value = value.size
    for c in range(lo, hi):
        out[c] = np.inf
        best[c] = 0
    for j in range(n_steps):
        c0 = max(lo, -(j + first_next))  # cells whose next cell lies inside ``value``
        c1 = min(hi, n_value - (j + first_next))
        if c1 <= c0:
            continue
        n = c1 - c0
        run = acc[:n]
        run[:] = 0.0
        for k in range(n_k):  # slices indexed from 0: the inner loops vectorise
            off = o[k, j]
            f = fr[k, j]
            x0 = fine[k, c0 + off : c0 + off + n]
            x1 = fine[k, c0 + off + 1 : c0 + off + 1 + n]
            for i in range(n):
                x = x0[i]
                run[i] += x + f * (x1[i] - x)
        fj = factor[j]
        shift = j + first_next
        nxt = value[c0 + shift : c0 + shift + n]
        cost = out[c0:c1]
        arg = best[c0:c1]
        for i in range(n):
            total = run[i] * fj + nxt[i]
            if total < cost[i]:
                cost[i] = total
                arg[i] = j


@nb.njit(cache=True, parallel=True)
def _leg_step(
    fine: NDArray[np.float64],
    o: NDArray[np.intp],
    fr: NDArray[np.float64],
    factor: NDArray[np.float64],
    first_next: int,
    value: NDArray[np.float64],
    best: NDArray[np.intp],
    out: NDArray[np.float64],
    n_threads: int,
) -> None:
    """One backward DP step: for every cell ``c`` (row of ``out``) the step ``j`` minimising
    leg cost (:func:`leg_costs`, from ``fine``/``o``/``fr``/``factor``) + ``value[c + j + first_next]``
    (``first_next``: offset of ``value``'s first cell for step 0; steps landing outside get inf).
    Blocks of cells run in parallel (two per thread of ``n_threads``); every cell's answer is computed
    alone, so it does not depend on the number of threads."""
    n_rows = out.size
    size = max(_MIN_CELL_BLOCK, (n_rows + 2 * n_threads - 1) // (2 * n_threads))
    n_blocks = (n_rows + size - 1) // size
    for blk in nb.prange(n_blocks):
        lo = blk * size
        hi = min(n_rows, lo + size)
        acc = np.empty(hi - lo)
        _leg_step_block(fine, o, fr, factor, first_next, value, best, out, lo, hi, acc)


def dp_pass(
    problem: SpeedProblem, weights: NDArray[np.float64], lat: Lattice, cancelled: CancelFn | None = None
) -> tuple[NDArray[np.float64], float]:
    """Speeds (kn) minimising ``sum_w weights_w E_w`` exactly on the lattice, and that minimum (uPa^2 s).

    ``cancelled()`` is asked before each leg; true raises :class:`DPCancelled`.
    """
    n = problem.n_legs
    table = problem.power_table(np.asarray(weights, dtype=float))  # (m, window)
    lo_n, hi_n = _reachable(lat, n, n)
    if not lo_n == hi_n == lat.n_cells:
        raise MuteError("internal: DP lattice does not end on the route length")
    value = np.zeros(1)  # V_n on cells [N, N]
    v_lo = lat.n_cells
    policy: list[NDArray[np.intp]] = [np.empty(0, dtype=np.intp)] * n
    offsets = _step_offsets(problem, lat)
    n_threads = nb.get_num_threads()
    for i in range(n - 1, -1, -1):
        _check(cancelled)
        lo, hi = _reachable(lat, n, i)
        fine, o, fr, factor = _leg_lattice(problem, lat, table, i, lo, hi, offsets)
        best = np.empty(hi - lo + 1, dtype=np.intp)
        new_value = np.empty(hi - lo + 1)
        _leg_step(fine, o, fr, factor, lo + lat.step_min - v_lo, value, best, new_value, n_threads)
        policy[i] = best
        value = new_value
        v_lo = lo
    steps = np.empty(n, dtype=np.intp)
    c = 0
    for i in range(n):
        lo, _ = _reachable(lat, n, i)
        steps[i] = lat.step_min + policy[i][c - lo]
        c += int(steps[i])
    if c != lat.n_cells:
        raise MuteError("internal: DP path does not end on the route length")
    return lat.speeds_kn(steps, problem.dt_s), float(value[0])


# ---------------------------------------------------------------------- operational constraints


@dataclass(frozen=True)
class OrderLattice:
    """The constrained DP's extra state: rate in lattice steps, hold legs, order budget, modes."""

    max_step: int
    """Largest change between consecutive legs (lattice steps)."""
    hold: int
    """Legs an ordered speed is held before the next order (>= 1)."""
    budget: int
    """Orders allowed; -1: no limit (no count in the state)."""
    ramps: bool
    """Track "changed at the last boundary, up / down" modes (needed when orders are limited or held)."""

    @property
    def n_k(self) -> int:
        return self.budget + 1 if self.budget >= 0 else 1

    @property
    def n_modes(self) -> int:
        return (self.hold + 2) if self.ramps else (self.hold if self.budget >= 0 or self.hold > 1 else 1)


def make_order_lattice(problem: SpeedProblem, lat: Lattice) -> OrderLattice:
    """The constraints of ``problem`` on lattice ``lat`` (rate rounded down to whole lattice steps)."""
    c = problem.constraints
    assert c is not None
    n_steps = lat.step_max - lat.step_min
    step_kn = c.max_step_kn(problem.dt_s)
    max_step = (
        n_steps if not math.isfinite(step_kn) else min(n_steps, int(step_kn / lat.speed_step_kn + 1e-9))
    )
    limited = c.max_orders is not None
    hold = c.hold_legs(problem.dt_s) if c.min_interval_min > 0 else 1
    ramps = limited or hold > 1
    left = c.orders_left
    return OrderLattice(max_step, hold, int(left) if left is not None else -1, ramps)


def _entry(problem: SpeedProblem, lat: Lattice, ol: OrderLattice) -> tuple[int, int, int] | None:
    """(lattice step index, mode, mode when settled) of the speed sailed before the first leg; None: a
    departure. The settled mode counts the legs still to wait (``entry_wait_legs``): a hold or a new
    order at the first boundary starts from it, a running order continues from the ramp mode."""
    c = problem.constraints
    if c is None or c.entry_speed_kn is None:
        return None
    a = round(c.entry_speed_kn * KN_M_S * problem.dt_s / lat.cell_m) - lat.step_min
    if ol.n_modes == 1:
        return a, 0, 0
    settled = ol.hold - 1 - c.entry_wait_legs(problem.dt_s)  # -1: the first leg must hold
    if c.entry_ramp != 0:
        return a, ol.hold if c.entry_ramp > 0 else ol.hold + 1, settled
    return a, settled, settled


def _exact_entry(
    problem: SpeedProblem, lat: Lattice, speeds: NDArray[np.float64], entry_step: int
) -> NDArray[np.float64]:
    """The lattice profile with its first legs held at the entry speed exactly (kn).

    The lattice holds the entry speed to within half a speed step; the held legs are set to it and
    the distance this moves is taken up by an equal shift of the later legs (which keeps every later
    change). Kept on the lattice when the shift would break a limit or a speed bound."""
    c = problem.constraints
    assert c is not None and c.entry_speed_kn is not None
    v_e = float(c.entry_speed_kn)
    n = speeds.size
    v_lat = float(lat.speeds_kn(np.array([entry_step + lat.step_min]), problem.dt_s)[0])
    held = 0
    while held < n and abs(speeds[held] - v_lat) <= 1e-9:
        held += 1
    if held == 0 or held == n:
        return speeds
    out = speeds.copy()
    out[:held] = v_e
    out[held:] += (speeds[:held] - v_e).sum() / (n - held)
    lo, hi = problem.speed_min_kn - 1e-9, problem.speed_max_kn + 1e-9
    ok = out.min() >= lo and out.max() <= hi and problem.is_feasible(out)[0]
    return out if ok else speeds


@nb.njit(cache=True)
def _transition(
    m: int, d: int, k: int, hold: int, max_step: int, ramps: bool, limited: bool
) -> tuple[int, int]:
    """Next (orders used, mode) after changing the lattice step by ``d`` in mode ``m``; (-1, -1): not allowed.

    Modes: ``0 .. hold-1`` = held 1 .. hold legs (the last one means "free to order"), ``hold`` = the
    speed rose at the last boundary (an order running: a further rise continues it), ``hold + 1`` = it
    fell. ``max_step`` is unused (every step within it is allowed) and kept for the signature.
    """
    top = hold - 1
    if d == 0:
        if m < top:
            return k, m + 1
        if m == top:
            return k, top
        return k, min(1, top)
    up = ramps and m == hold
    down = ramps and m == hold + 1
    if (up and d > 0) or (down and d < 0):
        k2 = k
    elif m == top or ((up or down) and hold <= 1):
        k2 = k + 1 if limited else k
    else:
        return -1, -1
    if ramps:
        return k2, hold if d > 0 else hold + 1
    return k2, 0


@nb.njit(cache=True)
def _constrained_step(
    cost: NDArray[np.float64],
    first_next: int,
    value: NDArray[np.float64],
    hold: int,
    max_step: int,
    ramps: bool,
    limited: bool,
    k_max: int,
    out: NDArray[np.float64],
    policy: NDArray[np.int8],
) -> None:
    """One backward step of the constrained DP (the transitions of :func:`_transition`, unrolled).

    ``cost`` (rows, A): this leg's energy from each cell for each step; ``value`` (rows_next, A, n_k, M):
    the next leg's values by (cell, this leg's step, orders used, mode), cell ``c + a + first_next``;
    ``out`` (rows, A, n_k, M): this leg's values by (cell, previous leg's step, orders, mode), for
    orders ``0 .. k_max`` (more cannot have been given by this leg: the rest stay inf);
    ``policy`` (rows, A, n_k, M - top): the chosen change of step (lattice steps) in the modes that
    choose (``m >= top = M - policy.shape[3]``; the others can only hold).
    """
    rows, n_a = cost.shape
    rows_next = value.shape[0]
    n_k = value.shape[2]
    n_m = value.shape[3]
    top = n_m - policy.shape[3]
    free = n_m == 1 and not limited  # rate only: any change within the rate, no state
    up_mode, down_mode = hold, hold + 1
    out[:] = np.inf
    for c in range(rows):
        for ap in range(n_a):
            lo = max(0, ap - max_step)
            hi = min(n_a - 1, ap + max_step)
            c0 = c + ap + first_next
            hold_ok = 0 <= c0 < rows_next
            hold_cost = cost[c, ap]
            for k in range(min(n_k, k_max + 1)):
                for m in range(n_m):
                    best = np.inf
                    bd = 0
                    if free:
                        for a2 in range(lo, hi + 1):
                            cn = c + a2 + first_next
                            if 0 <= cn < rows_next:
                                total = cost[c, a2] + value[cn, a2, 0, 0]
                                if total < best:
                                    best = total
                                    bd = a2 - ap
                        out[c, ap, k, m] = best
                        policy[c, ap, k, 0] = bd
                        continue
                    if hold_ok:  # no change: one more leg held
                        m2 = m + 1 if m < top else (top if m == top else min(1, top))
                        best = hold_cost + value[c0, ap, k, m2]
                    if m < top:  # still holding the last ordered speed: no choice
                        out[c, ap, k, m] = best
                        continue
                    for a2 in range(lo, hi + 1):
                        d = a2 - ap
                        if d == 0:
                            continue
                        if (m == up_mode and d > 0) or (m == down_mode and d < 0):
                            k2 = k  # the running order continues
                        elif m == top or hold <= 1:
                            k2 = k + 1 if limited else k  # a new order
                            if k2 >= n_k:
                                continue
                        else:
                            continue
                        cn = c + a2 + first_next
                        if cn < 0 or cn >= rows_next:
                            continue
                        m2 = (up_mode if d > 0 else down_mode) if ramps else 0
                        total = cost[c, a2] + value[cn, a2, k2, m2]
                        if total < best:
                            best = total
                            bd = d
                    out[c, ap, k, m] = best
                    policy[c, ap, k, m - top] = bd


@nb.njit(cache=True)
def _leg_cost_matrix(
    fine: NDArray[np.float64], o: NDArray[np.intp], fr: NDArray[np.float64], factor: NDArray[np.float64],
    n_rows: int,
) -> NDArray[np.float64]:  # fmt: skip
    """The leg cost (uPa^2 s) from each of ``n_rows`` cells for each step, (n_rows, n_steps)
    (as :func:`leg_costs`)."""
    n_k, n_steps = o.shape
    out = np.zeros((n_rows, n_steps))
    for j in range(n_steps):
        for k in range(n_k):
            off = o[k, j]
            f = fr[k, j]
            row = fine[k]
            for c in range(n_rows):
                x = row[c + off]
                out[c, j] += x + f * (row[c + off + 1] - x)
        for c in range(n_rows):
            out[c, j] *= factor[j]
    return out


def constrained_dp_pass(
    problem: SpeedProblem,
    weights: NDArray[np.float64],
    lat: Lattice,
    orders: OrderLattice | None = None,
    cancelled: CancelFn | None = None,
) -> tuple[NDArray[np.float64], float]:
    """As :func:`dp_pass` under ``problem.constraints``: the exact lattice optimum meeting every limit.

    Raises :class:`MuteError` when no lattice profile meets them (e.g. no order allowed and the route
    length is not a whole number of constant-speed legs).
    """
    ol = orders or make_order_lattice(problem, lat)
    entry = _entry(problem, lat, ol)
    n = problem.n_legs
    n_a = lat.step_max - lat.step_min + 1
    table = problem.power_table(np.asarray(weights, dtype=float))
    n_k, n_m = ol.n_k, ol.n_modes
    limited = ol.budget >= 0
    top = ol.hold - 1 if n_m > 1 else 0  # modes below ``top`` can only hold: no policy stored
    value = np.full((1, n_a, n_k, n_m), 0.0)  # V_n on cell N, any step/orders/mode
    v_lo = lat.n_cells
    policies: list[NDArray[np.int8]] = [np.empty((0, 0, 0, 0), dtype=np.int8)] * n
    first_cost = None
    offsets = _step_offsets(problem, lat)
    for i in range(n - 1, -1, -1):
        _check(cancelled)
        lo, hi = _reachable(lat, n, i)
        fine, o, fr, factor = _leg_lattice(problem, lat, table, i, lo, hi, offsets)
        cost = _leg_cost_matrix(fine, o, fr, factor, hi - lo + 1)
        first_next = lo + lat.step_min - v_lo
        if i == 0:
            first_cost = (cost, first_next)
            break
        out = np.empty((hi - lo + 1, n_a, n_k, n_m))
        pol = np.zeros((hi - lo + 1, n_a, n_k, n_m - top), dtype=np.int8 if ol.max_step <= 127 else np.int16)
        # orders given before leg i: the k-th starts at boundary >= 1 + (k - 1) hold,
        # so k <= 1 + (i - 2) / hold
        k_max = n_k - 1 if not limited else min(n_k - 1, 0 if i < 2 else 1 + (i - 2) // ol.hold)
        if entry is not None:  # the first leg may be an order too
            k_max = n_k - 1 if not limited else min(n_k - 1, 1 + (i - 1) // ol.hold)
        _constrained_step(cost, first_next, value, ol.hold, ol.max_step, ol.ramps, limited, k_max, out, pol)
        policies[i] = pol
        value = out
        v_lo = lo
    assert first_cost is not None
    cost0, first_next = first_cost
    start_mode = ol.hold - 1 if n_m > 1 else 0  # departure: settled, free to order
    totals = np.full(n_a, np.inf)
    starts = np.zeros((n_a, 2), dtype=np.intp)
    starts[:, 1] = start_mode
    for a in range(n_a):
        cn = a + first_next
        if not 0 <= cn < value.shape[0]:
            continue
        if entry is not None:  # the first leg follows the speed sailed before it
            d = a - entry[0]
            if abs(d) > ol.max_step:
                continue
            if n_m > 1 or limited:
                ramp = entry[1] >= ol.hold and (d > 0) == (entry[1] == ol.hold) and d != 0
                if ramp or entry[2] >= 0:
                    m_entry = entry[1] if ramp else entry[2]
                    k0, m0 = _transition(m_entry, d, 0, ol.hold, ol.max_step, ol.ramps, limited)
                elif d == 0:  # the last order settled just now: hold the first leg, then count
                    k0, m0 = 0, 0
                else:
                    continue
                if k0 < 0 or k0 >= n_k:
                    continue
                starts[a] = k0, m0
        totals[a] = cost0[0, a] + value[cn, a, starts[a, 0], starts[a, 1]]
    a = int(np.argmin(totals))
    best = float(totals[a])
    if not math.isfinite(best):
        raise MuteError(
            "no speed profile on the DP lattice meets the operational limits "
            f"({problem.constraints.describe() if problem.constraints else ''}) and arrives on time; "
            "allow more speed orders or a faster change"
        )
    steps = np.empty(n, dtype=np.intp)
    steps[0] = lat.step_min + a
    c, k, m = int(steps[0]), int(starts[a, 0]), int(starts[a, 1])
    for i in range(1, n):
        lo, _ = _reachable(lat, n, i)
        d = int(policies[i][c - lo, a, k, m - top]) if m >= top else 0
        if not (n_m == 1 and not limited):
            k, m = _transition(m, d, k, ol.hold, ol.max_step, ol.ramps, limited)
        a += d
        steps[i] = lat.step_min + a
        c += int(steps[i])
    if c != lat.n_cells:
        raise MuteError("internal: constrained DP path does not end on the route length")
    speeds = lat.speeds_kn(steps, problem.dt_s)
    return (speeds if entry is None else _exact_entry(problem, lat, speeds, entry[0])), best


def _mm(
    problem: SpeedProblem,
    lat: Lattice,
    settings: DPSettings,
    start: str,
    t0: float,
    initial: NDArray[np.float64] | None = None,
    on_progress: ProgressFn | None = None,
    cancelled: CancelFn | None = None,
) -> tuple[NDArray[np.float64], list[MMIteration], str]:
    x_prev = problem.constant_speeds() if initial is None else problem.repair(initial)[0]
    e_prev = problem.energy(x_prev)[0]
    history = [MMIteration(0, float(problem.objective(x_prev)[0]), float("nan"), 0, time.perf_counter() - t0)]
    w = np.ones(problem.n_whales) if start == "uniform" else 1.0 / e_prev
    reason = "max_iterations"
    constrained = problem.constraints is not None and problem.constraints.active
    # the start is a candidate only when it meets the limits (mid-voyage it may not follow the entry speed)
    start_ok = not constrained or bool(problem.is_feasible(x_prev)[0])
    best_x, best_j = x_prev, history[0].j_s_db if start_ok else math.inf
    orders = make_order_lattice(problem, lat) if constrained else None
    for it in range(1, settings.max_iterations + 1):
        try:
            if orders is not None:
                x, _ = constrained_dp_pass(problem, w / w.sum(), lat, orders, cancelled)
            else:
                x, _ = dp_pass(problem, w / w.sum(), lat, cancelled)
        except DPCancelled:
            reason = "cancelled"
            break
        e = problem.energy(x)[0]
        j = float(np.mean(10.0 * np.log10(e / 3600.0)))
        changed = int(np.sum(np.abs(x - x_prev) > 1e-9))
        history.append(MMIteration(it, j, float(np.sum(e / e_prev)), changed, time.perf_counter() - t0))
        if on_progress is not None:
            on_progress(history[-1])
        if j < best_j:
            best_x, best_j = x, j
        if problem.n_whales == 1:
            reason = "exact"
            break
        if it > 1 and (changed == 0 or history[-2].j_s_db - j < settings.tol_db):
            reason = "converged"
            break
        x_prev, e_prev = x, e
        w = 1.0 / e
    return best_x, history, reason


def _coarse_lattice(problem: SpeedProblem, s: DPSettings) -> Lattice | None:
    """The lattice of the coarse majorise-minimise stage, or None (factor 1, or it cannot reach)."""
    if s.coarse_factor <= 1:
        return None
    try:
        return make_lattice(problem, s.speed_step_kn * s.coarse_factor)
    except MuteError:
        return None


def optimise_dp(
    problem: SpeedProblem,
    settings: DPSettings | None = None,
    initial: NDArray[np.float64] | None = None,
    *,
    on_progress: ProgressFn | None = None,
    cancelled: CancelFn | None = None,
    **overrides: Any,
) -> SpeedResult:
    """DP (one whale: exact; several: majorise-minimise over DP passes) on ``problem``, then the polish.

    ``initial`` (kn, (n_legs,)): start the majorise-minimise at these speeds (repaired), e.g. a
    previous plan's when only the ETA or the speed bounds changed; it replaces ``settings.init``.
    ``on_progress`` / ``cancelled``: see the module docstring.
    """
    s = replace(settings or DPSettings(), **overrides)
    t0 = time.perf_counter()
    constrained = problem.constraints is not None and problem.constraints.active
    lat = make_lattice(problem, s.constrained_speed_step_kn if constrained else s.speed_step_kn)
    if initial is not None:
        starts: tuple[str, ...] = ("given",)
    elif problem.n_whales == 1:
        starts = ("constant",)
    else:
        starts = ("constant", "uniform") if s.init == "best" else (s.init,)
    x0 = None if initial is None else np.asarray(initial, dtype=float)
    cold = initial is None and not constrained and problem.n_whales > 1
    coarse = _coarse_lattice(problem, s) if cold else None  # a warm start goes straight to the fine lattice
    runs: list[tuple[NDArray[np.float64], list[MMIteration], str]] = []
    coarse_passes = 0
    for start in starts:
        if coarse is not None:
            x_c, h_c, why = _mm(problem, coarse, s, start, t0, x0, on_progress, cancelled)
            coarse_passes += len(h_c) - 1
            if why == "cancelled":
                runs.append((x_c, h_c, why))
                break
            x_f, h_f, why = _mm(problem, lat, s, "given", t0, x_c, on_progress, cancelled)
            fine = [replace(h, iteration=len(h_c) - 1 + h.iteration) for h in h_f[1:]]
            runs.append((x_f, [*h_c, *fine], why))  # one history: the coarse passes, then the fine
        else:
            runs.append(_mm(problem, lat, s, start, t0, x0, on_progress, cancelled))
        if runs[-1][2] == "cancelled":
            break
    starts = starts[: len(runs)]
    stopped = runs[-1][2] == "cancelled"
    best = int(np.argmin([min((h.j_s_db for h in run[1][1:]), default=run[1][0].j_s_db) for run in runs]))
    x, history, reason = runs[best]
    t_dp = time.perf_counter() - t0
    j_lattice = float(problem.objective(x)[0])
    info: dict[str, Any] = {
        "iterations": len(history) - 1,
        "termination": "cancelled" if stopped else reason,
        "converged": reason in ("exact", "converged") and not stopped,
        "start": starts[best],
        "passes": sum(len(run[1]) - 1 for run in runs),
        "coarse_passes": coarse_passes,
        "coarse_speed_step_kn": coarse.speed_step_kn if coarse is not None else None,
        "cell_m": lat.cell_m,
        "n_cells": lat.n_cells,
        "speed_step_kn": lat.speed_step_kn,
        "n_steps": lat.step_max - lat.step_min + 1,
        "j_s_lattice_db": j_lattice,
    }
    for start, run in zip(starts, runs, strict=True):
        info[f"j_s_history_{start}"] = [h.j_s_db for h in run[1]]
    timings = {"dp_s": t_dp}
    if constrained:
        orders = make_order_lattice(problem, lat)
        info["constraints"] = problem.constraints.describe() if problem.constraints else ""
        info["max_step_lattice_kn"] = orders.max_step * lat.speed_step_kn
        info["hold_legs"] = orders.hold
    if s.polish and not constrained and not stopped:
        t1 = time.perf_counter()
        x, nit = polish_speeds(problem, x)
        timings["polish_s"] = time.perf_counter() - t1
        info["polish_iterations"] = nit
        info["polish_gain_db"] = j_lattice - float(problem.objective(x)[0])
    timings["optimise_s"] = time.perf_counter() - t0
    return make_result(problem, x, "dp", timings, tuple(history), info, label="speeds (DP)")
