"""What a speed optimiser returns: speeds, voyage, J_s, per-whale SEL, TDT, timings and convergence."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mute_console.planning.speed.problem import SpeedProblem
from mute_console.voyage import NM_M, Voyage


@dataclass(frozen=True)
class GAProgress:
    """State of the GA after one generation (what :meth:`GASpeedOptimiser.step` returns)."""

    generation: int
    best_j_s_db: float
    """Best J_s so far (dB re 1 uPa^2 h)."""
    elapsed_s: float
    """Optimiser time so far, excluding pauses between steps (s)."""
    n_evaluations: int
    success_rate: float
    """Share of this generation's offspring that survived into the population (-)."""
    crossover_eta: float
    """SBX distribution index (-)."""
    mutation_eta: float
    """PM distribution index for the next generation (-), adapted to the population's diversity."""
    done: bool = False
    reason: str = ""
    progress: float = 0.0
    """Share of the generation or time budget used (0-1); 1 once done."""


@dataclass(frozen=True)
class MMIteration:
    """One majorise-minimise iteration of the DP: a DP pass on exposures weighted by 1/E_w."""

    iteration: int
    j_s_db: float
    """J_s of this iteration's speeds (dB re 1 uPa^2 h)."""
    surrogate: float
    """Majoriser value sum_w E_w / E_w(previous) at the new speeds (-); <= n_whale."""
    changed_legs: int
    elapsed_s: float


@dataclass(frozen=True)
class SpeedResult:
    """An optimised speed profile along a fixed route and everything needed to judge it."""

    method: str
    """``ga``, ``dp`` or ``constant``."""
    speeds_kn: NDArray[np.float64]
    """Speed per leg (kn), (n_legs,)."""
    voyage: Voyage
    j_s_db: float
    """J_s from the optimiser's tables (dB re 1 uPa^2 h)."""
    sel_db: NDArray[np.float64]
    """SEL per whale from the optimiser's tables (dB re 1 uPa^2 h), (n_whale,)."""
    tdt_m: float
    """Total distance travelled sum v_i dt (m)."""
    route_length_m: float
    eta_h: float
    start_time_s: float
    timings_s: dict[str, float]
    """``tables_s`` (problem build), ``optimise_s`` and, for the DP, per-pass times."""
    history: tuple[Any, ...] = ()
    """:class:`GAProgress` per generation or :class:`MMIteration` per DP pass."""
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def distance_error_m(self) -> float:
        """TDT - route length (m)."""
        return self.tdt_m - self.route_length_m

    @property
    def tdt_nm(self) -> float:
        return self.tdt_m / NM_M

    @property
    def j_s_history_db(self) -> NDArray[np.float64]:
        """Best J_s per generation (GA) or J_s per MM iteration (DP) (dB re 1 uPa^2 h)."""
        return np.array([getattr(h, "best_j_s_db", getattr(h, "j_s_db", np.nan)) for h in self.history])

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (no arrays but the speeds and SELs)."""
        return {
            "method": self.method,
            "j_s_db": self.j_s_db,
            "sel_db": [float(x) for x in self.sel_db],
            "speeds_kn": [float(x) for x in self.speeds_kn],
            "tdt_nm": self.tdt_nm,
            "distance_error_m": self.distance_error_m,
            "eta_h": self.eta_h,
            "timings_s": dict(self.timings_s),
            "iterations": len(self.history),
            "history": [asdict(h) for h in self.history],
            "info": {k: v for k, v in self.info.items() if isinstance(v, str | int | float | bool)},
        }


def make_result(
    problem: SpeedProblem,
    speeds_kn: NDArray[np.float64],
    method: str,
    timings_s: dict[str, float],
    history: tuple[Any, ...] = (),
    info: dict[str, Any] | None = None,
    label: str | None = None,
) -> SpeedResult:
    """Evaluate ``speeds_kn`` (kn) on ``problem`` and package the result."""
    v = np.asarray(speeds_kn, dtype=float).reshape(problem.n_legs)
    sel = problem.sel_db(v)[0]
    return SpeedResult(
        method=method,
        speeds_kn=v.copy(),
        voyage=problem.voyage(v, label=label or f"speeds ({method})"),
        j_s_db=float(sel.mean()),
        sel_db=sel,
        tdt_m=float(problem.tdt_m(v)[0]),
        route_length_m=problem.route.length_m,
        eta_h=problem.eta_h,
        start_time_s=problem.start_time_s,
        timings_s={"tables_s": problem.table.build_s, **timings_s},
        history=tuple(history),
        info=dict(info or {}),
    )


def constant_speed_result(problem: SpeedProblem) -> SpeedResult:
    """The constant-speed voyage that arrives on time (the reference every optimiser must beat)."""
    return make_result(problem, problem.constant_speeds(), "constant", {"optimise_s": 0.0})


def gap_db(result: SpeedResult, reference: SpeedResult) -> float:
    """J_s(result) - J_s(reference) (dB): e.g. the GA's gap to the DP (positive: GA worse)."""
    return result.j_s_db - reference.j_s_db
