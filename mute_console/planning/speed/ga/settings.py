"""The GA's settings: population, termination limits, operator parameters."""

from __future__ import annotations

from dataclasses import dataclass

from mute_console.errors import MuteError


@dataclass(frozen=True)
class GASettings:
    """GA settings (defaults: population 1000 as in the paper)."""

    population: int = 1000
    max_generations: int = 300
    time_budget_s: float = 60.0
    """Optimiser time budget (s)."""
    ftol_db: float = 1e-3
    """Stop when the best J_s improves by less than this over ``ftol_period`` generations (dB)."""
    ftol_period: int = 25
    seed: int = 0
    crossover_prob_var: float = 0.5
    """SBX: probability that a leg is recombined (-)."""
    crossover_eta: float = 5.0
    """SBX: distribution index (-)."""
    mutation_prob: float = 0.9
    """PM: probability that an offspring is mutated at all (-)."""
    mutation_prob_var: float | None = None
    """PM: probability per leg; default 1 / n_legs (-)."""
    mutation_eta: float = 20.0
    """PM: distribution index of the first generation, or throughout when not ``adaptive`` (-)."""
    segment_prob: float = 0.5
    """Segment mutation: probability that an offspring also has one run of consecutive legs shifted
    by one common offset, or set to a speed bound (-); 0 turns it off."""
    adaptive: bool = True
    """Set the PM distribution index from the population's diversity every generation."""
    diversity_scale: float = 1.0
    eta_bounds: tuple[float, float] = (2.0, 400.0)
    seed_constant_speed: bool = True
    progress_bar: bool = False

    def __post_init__(self) -> None:
        if self.population < 4 or self.max_generations < 1 or self.time_budget_s <= 0:
            raise MuteError("GA needs population >= 4, max_generations >= 1 and time_budget_s > 0")
        if self.diversity_scale <= 0 or not 0 < self.eta_bounds[0] < self.eta_bounds[1]:
            raise MuteError("GA needs diversity_scale > 0 and 0 < eta_bounds[0] < eta_bounds[1]")
