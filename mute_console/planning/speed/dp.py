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
"""

from __future__ import annotations

import math
import time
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

    def __post_init__(self) -> None:
        if not self.speed_step_kn > 0 or self.max_iterations < 1:
            raise MuteError("DP needs speed_step_kn > 0 and max_iterations >= 1")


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


def _leg_lattice(
    problem: SpeedProblem, lat: Lattice, table: NDArray[np.float64], leg: int, lo: int, hi: int
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Leg ``leg``'s table rows resampled at lattice points ``lo..`` (K, Lx), the (substep, step)
    lattice offsets (K, A) and lerp fractions (K, A), and the per-step factor (v / v_c)^6 dt / K (A,)."""
    K = problem.substeps
    steps = np.arange(lat.step_min, lat.step_max + 1)
    rows = leg * K + np.arange(K)
    offset = problem.frac[:, None] * steps[None, :]  # (K, A) cells
    o = np.floor(offset + 1e-12).astype(np.intp)
    fr = np.clip(offset - o, 0.0, 1.0)
    span = int(o.max()) + 2
    x = np.arange(lo, hi + span)  # lattice points needed
    u = x[None, :] / lat.refine - problem.window_start[rows][:, None]  # table coordinate, (K, Lx)
    u = np.clip(u, 0.0, problem.window - 1)
    i0 = np.minimum(u.astype(np.intp), problem.window - 2)
    t_rows = table[rows]  # (K, window)
    t0 = np.take_along_axis(t_rows, i0, axis=1)
    fine = t0 + (np.take_along_axis(t_rows, i0 + 1, axis=1) - t0) * (u - i0)  # (K, Lx)
    speeds = lat.speeds_kn(steps, problem.dt_s)
    factor = (speeds / problem.v_ref_kn) ** problem.speed_exponent * (problem.dt_s / K)
    return np.ascontiguousarray(fine), o, fr, factor


@nb.njit(cache=True, fastmath=True)
def _leg_step(
    fine: NDArray[np.float64],
    o: NDArray[np.intp],
    fr: NDArray[np.float64],
    factor: NDArray[np.float64],
    first_next: int,
    value: NDArray[np.float64],
    best: NDArray[np.intp],
    out: NDArray[np.float64],
) -> None:
    """One backward DP step: for every cell ``c`` (row of ``out``) the step ``j`` minimising
    leg cost (:func:`leg_costs`, from ``fine``/``o``/``fr``/``factor``) + ``value[c + j + first_next]``
    (``first_next``: offset of ``value``'s first cell for step 0; steps landing outside get inf)."""
    n_k, n_steps = o.shape
    n_rows = out.size
    n_value = value.size
    out[:] = np.inf
    best[:] = 0
    acc = np.empty(n_rows)
    for j in range(n_steps):  # contiguous runs of cells: the inner loops vectorise
        c0 = max(0, -(j + first_next))  # cells whose next cell lies inside ``value``
        c1 = min(n_rows, n_value - (j + first_next))
        if c1 <= c0:
            continue
        acc[c0:c1] = 0.0
        for k in range(n_k):
            off = o[k, j]
            f = fr[k, j]
            row = fine[k]
            for c in range(c0, c1):
                x = row[c + off]
                acc[c] += x + f * (row[c + off + 1] - x)
        fj = factor[j]
        shift = j + first_next
        for c in range(c0, c1):
            total = acc[c] * fj + value[c + shift]
            if total < out[c]:
                out[c] = total
                best[c] = j


def dp_pass(
    problem: SpeedProblem, weights: NDArray[np.float64], lat: Lattice
) -> tuple[NDArray[np.float64], float]:
    """Speeds (kn) minimising ``sum_w weights_w E_w`` exactly on the lattice, and that minimum (uPa^2 s)."""
    n = problem.n_legs
    table = problem.power_table(np.asarray(weights, dtype=float))  # (m, window)
    lo_n, hi_n = _reachable(lat, n, n)
    if not lo_n == hi_n == lat.n_cells:
        raise MuteError("internal: DP lattice does not end on the route length")
    value = np.zeros(1)  # V_n on cells [N, N]
    v_lo = lat.n_cells
    policy: list[NDArray[np.intp]] = [np.empty(0, dtype=np.intp)] * n
    for i in range(n - 1, -1, -1):
        lo, hi = _reachable(lat, n, i)
        fine, o, fr, factor = _leg_lattice(problem, lat, table, i, lo, hi)
        best = np.empty(hi - lo + 1, dtype=np.intp)
        new_value = np.empty(hi - lo + 1)
        _leg_step(fine, o, fr, factor, lo + lat.step_min - v_lo, value, best, new_value)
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


def _mm(
    problem: SpeedProblem,
    lat: Lattice,
    settings: DPSettings,
    start: str,
    t0: float,
    initial: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], list[MMIteration], str]:
    x_prev = problem.constant_speeds() if initial is None else problem.repair(initial)[0]
    e_prev = problem.energy(x_prev)[0]
    history = [MMIteration(0, float(problem.objective(x_prev)[0]), float("nan"), 0, time.perf_counter() - t0)]
    w = np.ones(problem.n_whales) if start == "uniform" else 1.0 / e_prev
    best_x, best_j = x_prev, history[0].j_s_db
    reason = "max_iterations"
    for it in range(1, settings.max_iterations + 1):
        x, _ = dp_pass(problem, w / w.sum(), lat)
        e = problem.energy(x)[0]
        j = float(np.mean(10.0 * np.log10(e / 3600.0)))
        changed = int(np.sum(np.abs(x - x_prev) > 1e-9))
        history.append(MMIteration(it, j, float(np.sum(e / e_prev)), changed, time.perf_counter() - t0))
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


def optimise_dp(
    problem: SpeedProblem,
    settings: DPSettings | None = None,
    initial: NDArray[np.float64] | None = None,
    **overrides: Any,
) -> SpeedResult:
    """DP (one whale: exact; several: majorise-minimise over DP passes) on ``problem``, then the polish.

    ``initial`` (kn, (n_legs,)): start the majorise-minimise at these speeds (repaired), e.g. a
    previous plan's when only the ETA or the speed bounds changed; it replaces ``settings.init``.
    """
    s = replace(settings or DPSettings(), **overrides)
    t0 = time.perf_counter()
    lat = make_lattice(problem, s.speed_step_kn)
    if initial is not None:
        starts: tuple[str, ...] = ("given",)
    elif problem.n_whales == 1:
        starts = ("constant",)
    else:
        starts = ("constant", "uniform") if s.init == "best" else (s.init,)
    x0 = None if initial is None else np.asarray(initial, dtype=float)
    runs = [_mm(problem, lat, s, start, t0, x0) for start in starts]
    best = int(np.argmin([min(h.j_s_db for h in run[1][1:]) for run in runs]))
    x, history, reason = runs[best]
    t_dp = time.perf_counter() - t0
    j_lattice = float(problem.objective(x)[0])
    info: dict[str, Any] = {
        "iterations": len(history) - 1,
        "termination": reason,
        "converged": reason in ("exact", "converged"),
        "start": starts[best],
        "passes": sum(len(run[1]) - 1 for run in runs),
        "cell_m": lat.cell_m,
        "n_cells": lat.n_cells,
        "speed_step_kn": lat.speed_step_kn,
        "n_steps": lat.step_max - lat.step_min + 1,
        "j_s_lattice_db": j_lattice,
    }
    for start, run in zip(starts, runs, strict=True):
        info[f"j_s_history_{start}"] = [h.j_s_db for h in run[1]]
    timings = {"dp_s": t_dp}
    if s.polish:
        t1 = time.perf_counter()
        x, nit = polish_speeds(problem, x)
        timings["polish_s"] = time.perf_counter() - t1
        info["polish_iterations"] = nit
        info["polish_gain_db"] = j_lattice - float(problem.objective(x)[0])
    timings["optimise_s"] = time.perf_counter() - t0
    return make_result(problem, x, "dp", timings, tuple(history), info, label="speeds (DP)")
