"""Exposure metering: received levels at every step and the SEL accumulated by each whale.

Each step of the simulation stands for ``dt_s`` seconds centred on its time
(the midpoint rule of :func:`~mute_console.planning.exposure.sample_voyage`).
The meter evaluates that one sample with
:func:`~mute_console.planning.exposure.voyage_exposure`, the planner's own
exposure model (JOMOPANS-ECHO source, TL field, weighting, power sum), and
adds its energy to each whale's running total, so the logged SEL of a voyage
is the planner's SEL of the same voyage.

Units: levels dB re 1 uPa, energy uPa^2 s, SEL dB re 1 uPa^2 h.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.metrics import SECONDS_PER_HOUR
from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.planning.exposure import VoyageSamples, voyage_exposure
from mute_console.scenario import Scenario
from mute_console.sim.ship_agent import MIN_SOURCE_SPEED_KN


def energy_to_sel_db(energy: NDArray[np.float64]) -> NDArray[np.float64]:
    """SEL (dB re 1 uPa^2 h) from sound exposure (uPa^2 s); zero energy gives -inf."""
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(np.asarray(energy, dtype=float) / SECONDS_PER_HOUR)


@dataclass(frozen=True)
class StepExposure:
    """What the whales receive during one step."""

    received_band_db: NDArray[np.float64]
    """(n_whale, n_band) (dB re 1 uPa)."""
    received_db: NDArray[np.float64]
    """Broadband (n_whale,) (dB re 1 uPa)."""
    energy: NDArray[np.float64]
    """Sound exposure of this step (n_whale,) (uPa^2 s)."""
    cumulative_sel_db: NDArray[np.float64]
    """SEL since departure including this step (n_whale,) (dB re 1 uPa^2 h)."""


class ExposureMeter:
    """Per-whale exposure of ``scenario``'s ship through ``field``; whales are tracked by id."""

    def __init__(self, scenario: Scenario, field: TransmissionLossField) -> None:
        self.ship_class = scenario.ship.je_class
        self.length_m = scenario.ship.length_m
        self.weighting = scenario.environment.weighting
        self.field = field
        self._energy: dict[str, float] = {}

    def measure(
        self,
        t_s: float,
        dt_s: float,
        ship_xy_m: tuple[float, float],
        speed_kn: float,
        ids: Sequence[str],
        whale_xy_m: NDArray[np.float64],
        whale_depth_m: NDArray[np.float64],
    ) -> StepExposure:
        """One step at ``t_s`` (s) standing for ``dt_s`` (s): ship at ``ship_xy_m`` (m), ``speed_kn`` (kn)."""
        samples = VoyageSamples(
            times_s=np.array([float(t_s)]),
            dt_s=np.array([float(dt_s)]),
            ship_xy_m=np.array([ship_xy_m], dtype=float),
            speed_kn=np.array([max(float(speed_kn), MIN_SOURCE_SPEED_KN)]),
            leg=np.zeros(1, dtype=np.int_),
        )
        wxy = np.asarray(whale_xy_m, dtype=float).reshape(-1, 1, 2)
        wz = np.asarray(whale_depth_m, dtype=float).reshape(-1, 1)
        exp = voyage_exposure(samples, self.ship_class, self.length_m, wxy, wz, self.field, self.weighting)
        energy = 10.0 ** (exp.received_db[:, 0] / 10.0) * float(dt_s)
        total = np.empty(len(ids))
        for i, wid in enumerate(ids):
            self._energy[wid] = self._energy.get(wid, 0.0) + float(energy[i])
            total[i] = self._energy[wid]
        return StepExposure(
            received_band_db=exp.received_band_db[:, 0, :],
            received_db=exp.received_db[:, 0],
            energy=energy,
            cumulative_sel_db=energy_to_sel_db(total),
        )

    def energy(self, whale_id: str) -> float:
        """Sound exposure of ``whale_id`` so far (uPa^2 s)."""
        return self._energy.get(whale_id, 0.0)

    def sel_db(self) -> dict[str, float]:
        """SEL so far per whale id (dB re 1 uPa^2 h)."""
        return {k: float(energy_to_sel_db(np.array(v))) for k, v in self._energy.items()}
