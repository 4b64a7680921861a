"""The speed GA wired up and driven by pymoo's ask/tell loop, one generation per :meth:`step`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pymoo.problems.static import StaticProblem

from mute_console.errors import MuteError
from mute_console.planning.speed.ga.algorithm import SpeedGA
from mute_console.planning.speed.ga.callback import GACallback
from mute_console.planning.speed.ga.problem import ArrayPopulation, PymooSpeedProblem
from mute_console.planning.speed.ga.settings import GASettings
from mute_console.planning.speed.ga.termination import GATermination
from mute_console.planning.speed.problem import SpeedProblem
from mute_console.planning.speed.result import GAProgress, SpeedResult, make_result


class GASpeedOptimiser:
    """The GA on ``problem``: :class:`.SpeedGA` set up with a :class:`.GATermination` and a
    :class:`.GACallback`; ``step()`` runs one generation and returns its :class:`GAProgress`.

    ``initial`` (kn, (k, n_legs)): warm-start individuals. ``on_progress(progress)`` is told every
    generation; ``cancelled()`` is asked every generation and stops the run when true (reason
    ``cancelled``; the result is the best so far). ``ask()`` / ``tell(j_s)`` split a generation for
    evaluation elsewhere.
    """

    def __init__(
        self,
        problem: SpeedProblem,
        settings: GASettings | None = None,
        initial: ArrayLike | None = None,
        *,
        on_progress: Callable[[GAProgress], None] | None = None,
        cancelled: Callable[[], bool] | None = None,
    ) -> None:
        self.problem = problem
        self.settings = s = settings or GASettings()
        self.pymoo_problem = PymooSpeedProblem(problem)
        self.termination = GATermination.from_settings(s)
        self.callback = GACallback(on_progress, cancelled, s.progress_bar, s.max_generations)
        self.algorithm = SpeedGA(s, initial)
        self.algorithm.setup(self.pymoo_problem, termination=self.termination, callback=self.callback)
        self._pending: ArrayPopulation | None = None

    # ------------------------------------------------------------------ state

    @property
    def done(self) -> bool:
        return not self.algorithm.has_next()

    @property
    def reason(self) -> str:
        """Why the run ended (``max_generations``, ``time_budget``, ``ftol``, ``cancelled``, ...); ""
        while it runs."""
        return self.termination.reason

    @property
    def history(self) -> list[GAProgress]:
        return self.callback.history

    @property
    def generation(self) -> int:
        return len(self.history)

    @property
    def X(self) -> NDArray[np.float64] | None:  # noqa: N802 (pymoo's name)
        """The population's speeds (kn), (pop, n_legs), best first; None before the first tell."""
        return self.algorithm.X

    @property
    def eta_m(self) -> float:
        """The PM distribution index for the next generation (-)."""
        return self.algorithm.eta_m

    @property
    def elapsed_s(self) -> float:
        return self.algorithm.elapsed_s

    @property
    def best_speeds_kn(self) -> NDArray[np.float64]:
        """Best speeds so far (kn), (n_legs,)."""
        if self.algorithm.X is None:
            raise MuteError("no generation has been evaluated yet")
        return self.algorithm.X[0].copy()

    # ------------------------------------------------------------------ ask / tell

    def _ask(self) -> ArrayPopulation:
        if self.done:
            raise MuteError(f"the GA has finished ({self.reason})")
        if self._pending is None:
            pop = self.algorithm.ask()
            if pop is None:  # the algorithm stopped itself (no new candidates)
                if self.history:
                    self.history[-1] = replace(self.history[-1], done=True, reason=self.reason, progress=1.0)
                raise MuteError("the GA could not create new candidates (population collapsed)")
            self._pending = pop
        return self._pending

    def ask(self) -> NDArray[np.float64]:
        """Candidate speeds (kn) of the next generation, already repaired, (n_candidates, n_legs).

        The first call gives the initial population. Hand their J_s back with
        :meth:`tell`; asking again before telling returns the same candidates.
        """
        return self._ask().X.copy()

    def tell(self, j_s_db: ArrayLike | None = None) -> GAProgress:
        """Finish the generation asked for: ``j_s_db`` (dB) per candidate, or ``None`` to evaluate here."""
        if self._pending is None:
            raise MuteError("tell() without ask()")
        pop, self._pending = self._pending, None
        evaluator = self.algorithm.evaluator
        if j_s_db is None:
            evaluator.eval(self.pymoo_problem, pop)
        else:
            F = np.asarray(j_s_db, dtype=float).reshape(-1)
            if F.shape[0] != len(pop):
                self._pending = pop
                raise MuteError(f"tell() needs {len(pop)} J_s values, got {F.shape[0]}")
            p = self.problem
            G = np.abs(p.distance_error_m(pop.X)) - p.distance_tolerance_m
            evaluator.eval(StaticProblem(self.pymoo_problem, F=F[:, None], G=G[:, None]), pop)
        self.algorithm.tell(infills=pop)
        return self.history[-1]

    def step(self) -> GAProgress:
        """Run one generation (ask, evaluate, tell); the first call evaluates the initial population."""
        if self.done:
            return self.history[-1]
        try:
            self._ask()
        except MuteError:
            if self.history:
                return self.history[-1]
            raise
        return self.tell()

    def run(self) -> SpeedResult:
        """Step until the termination holds; return the result."""
        while not self.done:
            self.step()
        return self.result()

    def result(self) -> SpeedResult:
        """The best individual so far as a :class:`SpeedResult`."""
        s = self.settings
        return make_result(
            self.problem,
            self.best_speeds_kn,
            "ga",
            {"optimise_s": self.elapsed_s},
            tuple(self.history),
            {
                "generations": self.generation,
                "n_evaluations": int(self.algorithm.evaluator.n_eval),
                "termination": self.reason or "running",
                "population": s.population,
                "seed": s.seed,
                "adaptive": s.adaptive,
                "warm_start": self.algorithm.initial is not None,
            },
            label="speeds (GA)",
        )


def optimise_ga(
    problem: SpeedProblem,
    settings: GASettings | None = None,
    initial: ArrayLike | None = None,
    *,
    on_progress: Callable[[GAProgress], None] | None = None,
    cancelled: Callable[[], bool] | None = None,
    **overrides: Any,
) -> SpeedResult:
    """Run the GA to termination; ``overrides`` replace fields of ``settings`` (e.g. ``seed=3``).

    ``initial`` (kn): optional warm-start individuals; ``on_progress`` / ``cancelled``: see
    :class:`GASpeedOptimiser`.
    """
    s = replace(settings or GASettings(), **overrides)
    return GASpeedOptimiser(problem, s, initial, on_progress=on_progress, cancelled=cancelled).run()
