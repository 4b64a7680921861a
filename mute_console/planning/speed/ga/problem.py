"""The speed problem as a pymoo ``Problem``, its population as arrays, and the batch evaluator."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from pymoo.core.evaluator import Evaluator
from pymoo.core.problem import Problem

from mute_console.planning.speed.problem import SpeedProblem


class PymooSpeedProblem(Problem):
    """pymoo view of a :class:`SpeedProblem`: F = J_s (dB), G = |TDT - l| - tol (m); vectorised."""

    def __init__(self, problem: SpeedProblem) -> None:
        super().__init__(
            n_var=problem.n_legs,
            n_obj=1,
            n_ieq_constr=1,
            xl=np.full(problem.n_legs, problem.speed_min_kn),
            xu=np.full(problem.n_legs, problem.speed_max_kn),
            vtype=float,
        )
        self.speed_problem = problem

    def _evaluate(self, X: NDArray[np.float64], out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        p = self.speed_problem
        out["F"] = p.objective(X)[:, None]
        out["G"] = (np.abs(p.distance_error_m(X)) - p.distance_tolerance_m)[:, None]


class ArrayPopulation:
    """Candidates as arrays: ``X`` speeds (kn) (n, n_legs), ``F`` J_s (dB) (n, 1), ``G`` (m) (n, 1).

    Holds what pymoo's ``Population`` holds for the GA loop (``get``, ``set``, ``len``) without
    one ``Individual`` object per candidate. ``CV`` is the constraint violation max(0, G) (m), (n,).
    """

    def __init__(self, X: NDArray[np.float64]) -> None:
        self.X = X
        self.F: NDArray[np.float64] | None = None
        self.G: NDArray[np.float64] | None = None
        self.data: dict[str, Any] = {}

    def __len__(self) -> int:
        return int(self.X.shape[0])

    @property
    def CV(self) -> NDArray[np.float64]:  # noqa: N802 (pymoo's name)
        if self.G is None:
            raise ValueError("the population has not been evaluated")
        return np.maximum(self.G, 0.0).sum(axis=1)

    @property
    def evaluated(self) -> bool:
        return self.F is not None and self.G is not None

    def set(self, *args: Any, **kwargs: Any) -> ArrayPopulation:
        """Set attributes by name: ``set("F", F)`` or ``set(F=F, G=G)`` (others go to ``data``)."""
        values = dict(zip(args[::2], args[1::2], strict=True)) | kwargs
        for key, value in values.items():
            if key in ("X", "F", "G"):
                setattr(self, key, np.asarray(value, dtype=float))
            else:
                self.data[key] = value
        return self

    def get(self, *keys: str) -> Any:
        """The arrays named (``X``, ``F``, ``G``, ``CV``, or a ``data`` key); a tuple for several."""
        values = [getattr(self, k) if k in ("X", "F", "G", "CV") else self.data.get(k) for k in keys]
        return values[0] if len(values) == 1 else tuple(values)


class BatchEvaluator(Evaluator):
    """pymoo ``Evaluator`` for an :class:`ArrayPopulation`: one vectorised ``problem.evaluate`` call."""

    def eval(self, problem: Problem, pop: Any, *args: Any, count_evals: bool = True, **kwargs: Any) -> Any:
        if not isinstance(pop, ArrayPopulation):
            return super().eval(problem, pop, *args, count_evals=count_evals, **kwargs)
        kwargs.pop("skip_already_evaluated", None)
        kwargs.pop("evaluate_values_of", None)
        out = problem.evaluate(pop.X, return_values_of=["F", "G"], return_as_dictionary=True, **kwargs)
        pop.set(F=out["F"], G=out["G"])
        if count_evals:
            self.n_eval += len(pop)
        return pop
