"""A fuel and CO2 estimate of a voyage from its speeds (t).

Propulsion power follows the admiralty formula ``P = D^(2/3) v^3 / C`` (kW; D
displacement in t, v in kn, C the admiralty coefficient), so the fuel of a
voyage is ``SFOC * sum_i P(v_i) t_i``, i.e. proportional to ``sum v^2 x
distance``. Defaults, stated as class defaults and not the ship's data:
D = 1.025 t/m^3 * Cb * L * (L / 6.5) * draught, with the block coefficient Cb by
JE class (:data:`BLOCK_COEFFICIENT`); C = 500 t^(2/3) kn^3/kW (a usual value for
cargo ships); SFOC 190 g/kWh (a slow-speed two-stroke on heavy fuel oil); CO2
3.114 t per t of fuel (the IMO carbon factor of HFO, MEPC.308(73)). Only the
ratios between voyages of one ship are meaningful.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from mute_console.scenario import Scenario
    from mute_console.voyage import Voyage

SEAWATER_T_M3 = 1.025
BEAM_RATIO = 6.5
"""L / B of the displacement default (-)."""
ADMIRALTY_COEFFICIENT = 500.0
"""C in P = D^(2/3) v^3 / C (t^(2/3) kn^3 / kW): a class default, not a sea-trial value."""
SFOC_G_KWH = 190.0
"""Specific fuel oil consumption (g/kWh)."""
CO2_PER_FUEL = 3.114
"""t CO2 per t of heavy fuel oil (IMO MEPC.308(73) carbon factor)."""
BLOCK_COEFFICIENT: dict[str, float] = {
    "container": 0.65,
    "vehicle_carrier": 0.62,
    "cruise": 0.65,
    "passenger": 0.60,
    "bulker": 0.82,
    "tanker": 0.82,
    "other": 0.70,
}
"""Cb by JE class (-); classes not listed: 0.55 (small craft, tugs, naval)."""


@dataclass(frozen=True)
class FuelModel:
    """The admiralty-coefficient fuel estimate of one ship (see the module doc)."""

    displacement_t: float
    admiralty: float = ADMIRALTY_COEFFICIENT
    sfoc_g_kwh: float = SFOC_G_KWH

    @classmethod
    def for_ship(cls, je_class: str, length_m: float, draft_m: float) -> FuelModel:
        cb = BLOCK_COEFFICIENT.get(je_class, 0.55)
        return cls(SEAWATER_T_M3 * cb * length_m * (length_m / BEAM_RATIO) * draft_m)

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> FuelModel:
        """The estimate for the scenario's ship."""
        ship = scenario.ship
        return cls.for_ship(ship.je_class, ship.length_m, ship.draft_m)

    def power_kw(self, speed_kn: np.ndarray) -> np.ndarray:
        return self.displacement_t ** (2.0 / 3.0) * np.asarray(speed_kn, float) ** 3 / self.admiralty

    def fuel_t(self, voyage: Voyage) -> float:
        """Fuel for the voyage (t): SFOC * sum P(v_i) * t_i."""
        hours = np.diff(voyage.times_s) / 3600.0
        return float(np.sum(self.power_kw(voyage.speeds_kn) * hours)) * self.sfoc_g_kwh * 1e-6

    def describe(self) -> dict[str, Any]:
        return {
            "formula": "fuel = SFOC * sum_i D^(2/3) v_i^3 / C * t_i (admiralty coefficient; an estimate)",
            "displacement_t": self.displacement_t,
            "admiralty_coefficient": self.admiralty,
            "sfoc_g_kwh": self.sfoc_g_kwh,
            "co2_t_per_t_fuel": CO2_PER_FUEL,
        }
