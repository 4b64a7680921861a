"""Continuous local refinement of a speed profile: spectral projected gradient on the exact tables.

The DP is exact on its lattice of speeds (steps of ~0.1 kn); this polish
removes the lattice error by a local continuous search on the same tabulated
objective over the feasible set ``{v_min <= v_i <= v_max, sum v_i dt = l}``
(convex, with the exact Euclidean projection
:func:`~mute_console.planning.speed.problem.project_speeds`). It is the
spectral projected gradient method (Birgin, Martinez & Raydan 2000, SIAM J.
Optim. 10:1196) with a monotone Armijo search: step ``d = P(x - a g) - x``
with the Barzilai-Borwein scale ``a``, backtracked by halving; all trial
points of a search are evaluated in one vectorised call. Every iterate is
feasible and J_s never increases.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mute_console.planning.speed.problem import SpeedProblem

ARMIJO = 1e-4
TRIALS = 12
"""Step halvings tried per iteration (all evaluated at once)."""


def polish_speeds(
    problem: SpeedProblem,
    speeds_kn: NDArray[np.float64],
    max_iterations: int = 300,
    tol_kn: float = 1e-7,
    tol_db: float = 1e-9,
) -> tuple[NDArray[np.float64], int]:
    """Locally refined speeds (kn), (n_legs,), never worse than ``speeds_kn``, and the iteration count.

    Stops when the projected-gradient step is below ``tol_kn`` (kn, max norm),
    after three iterations in a row gaining less than ``tol_db`` (dB), or
    after ``max_iterations``.
    """
    x = problem.repair(np.asarray(speeds_kn, dtype=float))[0]
    f_pop, g_pop = problem.objective_and_gradient(x)
    f, g = float(f_pop[0]), g_pop[0]
    span = problem.speed_max_kn - problem.speed_min_kn
    alpha = 0.1 * span / max(float(np.max(np.abs(g))), 1e-12)  # first step moves ~0.1 of the bound range
    halvings = 0.5 ** np.arange(TRIALS)
    iterations, stalled = 0, 0
    while iterations < max_iterations:
        iterations += 1
        d = problem.repair(x - alpha * g)[0] - x
        if float(np.max(np.abs(d))) < tol_kn:
            break
        slope = float(g @ d)
        if slope >= 0.0:  # not a descent direction (kink or round-off): stop
            break
        trials = x[None, :] + halvings[:, None] * d[None, :]
        values = problem.objective(trials)
        ok = values <= f + ARMIJO * halvings * slope
        if not ok.any():
            alpha *= halvings[-1]  # even the shortest trial failed: shrink the scale and retry
            stalled += 1
            if stalled >= 3:
                break
            continue
        k = int(np.argmax(ok))
        x_new = trials[k]
        f_pop, g_pop = problem.objective_and_gradient(x_new)
        f_new, g_new = float(f_pop[0]), g_pop[0]
        s, y = x_new - x, g_new - g
        sy = float(s @ y)
        alpha = float(np.clip(float(s @ s) / sy, 1e-8 * span, 1e3 * span)) if sy > 0 else 1e3 * span
        stalled = stalled + 1 if f - f_new < tol_db else 0
        x, f, g = x_new, f_new, g_new
        if stalled >= 3:
            break
    return x, iterations
