"""The speed GA in pymoo's parts, one module each.

* :mod:`.settings`: :class:`GASettings`.
* :mod:`.problem`: :class:`PymooSpeedProblem` (the speed problem as a pymoo ``Problem``),
  :class:`ArrayPopulation` (candidates as arrays) and :class:`BatchEvaluator`.
* :mod:`.algorithm`: :class:`SpeedGA`, the pymoo ``Algorithm`` (operators, survival, adaptive
  mutation).
* :mod:`.termination`: :class:`GATermination` (generations, time budget, stagnation, stop).
* :mod:`.callback`: :class:`GACallback` (progress records, progress bar, cancel check).
* :mod:`.optimiser`: :class:`GASpeedOptimiser` / :func:`optimise_ga`, the ask/tell loop.
"""

from mute_console.planning.speed.ga.algorithm import SpeedGA
from mute_console.planning.speed.ga.callback import GACallback
from mute_console.planning.speed.ga.optimiser import GASpeedOptimiser, optimise_ga
from mute_console.planning.speed.ga.problem import ArrayPopulation, BatchEvaluator, PymooSpeedProblem
from mute_console.planning.speed.ga.settings import GASettings
from mute_console.planning.speed.ga.termination import GATermination

__all__ = [
    "ArrayPopulation",
    "BatchEvaluator",
    "GACallback",
    "GASettings",
    "GASpeedOptimiser",
    "GATermination",
    "PymooSpeedProblem",
    "SpeedGA",
    "optimise_ga",
]
