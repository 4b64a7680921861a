"""Speed-separable source-level models: reference band levels plus one speed term.

For these models the band level of a ship at speed ``v`` (kn) is

    L_b(v) = L_b(v_ref) + 10 n log10(v / v_ref)          (dB re 1 uPa m)

with the same speed term in every band: the model gives the ship's reference
band levels ``L_b(v_ref)`` at its reference speed ``v_ref`` (kn) and the
exponent ``n`` (radiated power grows as ``v^n``). JOMOPANS-ECHO (``n = 6``,
``v_ref`` the class reference speed) and Ross (``n = 5``, ``v_ref = 10 kn``)
are such models; Wittekind and RANDI are not.

Everything that needs a ship's source level at many speeds (exposure, the
speed optimiser's tables, the route cost raster, the simulator, the maps)
asks :func:`~mute_console.acoustics.source_levels.ship_source_levels` for one
:class:`ShipSourceLevels` and evaluates it at any speed or array of speeds.
The speed optimiser uses the power law itself: it tabulates the received
power at ``v_ref`` and scales each leg by ``(v / v_ref)^n``.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.bands import STANDARD_BANDS, BandSet, power_sum_db
from mute_console.acoustics.source_levels.base import SourceLevelModel
from mute_console.acoustics.source_levels.ship import Ship
from mute_console.errors import MuteError


@dataclass(frozen=True)
class ShipSourceLevels:
    """One ship's band source levels at any speed: ``reference_band_db + speed_term_db(v)``."""

    model: str
    """Registry name of the model, e.g. ``"jomopans-echo"``."""
    bands: BandSet
    reference_band_db: NDArray[np.float64]
    """Band levels at :attr:`reference_speed_kn` (dB re 1 uPa m), (n_band,), read-only."""
    reference_speed_kn: float
    """The speed of :attr:`reference_band_db` (kn)."""
    speed_exponent: int
    """``n`` of the speed term ``10 n log10(v / v_ref)`` (dB)."""
    assumed_inputs: dict[str, Any] = field(default_factory=dict)
    """Ship inputs the model needed but was not given, with the defaults used."""

    def speed_term_db(self, speed_kn: ArrayLike) -> NDArray[np.float64]:
        """``10 n log10(v / v_ref)`` (dB) for speeds ``speed_kn`` (kn, > 0); the shape of ``speed_kn``."""
        v = np.asarray(speed_kn, dtype=float)
        if np.any(~np.isfinite(v)) or np.any(v <= 0):
            raise MuteError("speed_kn must be > 0 kn")
        return (10.0 * self.speed_exponent) * np.log10(v / self.reference_speed_kn)

    def band_levels_db(self, speed_kn: ArrayLike) -> NDArray[np.float64]:
        """Band levels (dB re 1 uPa m), shape ``shape(speed_kn) + (n_band,)``, for speeds (kn)."""
        return self.speed_term_db(speed_kn)[..., np.newaxis] + self.reference_band_db

    def broadband_db(self, speed_kn: ArrayLike) -> NDArray[np.float64]:
        """Broadband level (dB re 1 uPa m): power sum of :meth:`band_levels_db`; shape ``shape(speed_kn)``."""
        return power_sum_db(self.band_levels_db(speed_kn), axis=-1)


class SpeedSeparableModel(SourceLevelModel):
    """A source-level model whose band levels are reference levels plus one speed term (module doc)."""

    speed_exponent: ClassVar[int]
    """``n``: band levels grow by ``10 n log10(v / v_ref)`` dB."""

    @abstractmethod
    def reference_speed_kn(self, ship: Ship) -> float:
        """The reference speed ``v_ref`` (kn) for ``ship`` (its ``speed_kn`` is not read)."""

    @abstractmethod
    def reference_band_levels_db(self, ship: Ship, bands: BandSet = STANDARD_BANDS) -> NDArray[np.float64]:
        """Band levels at ``v_ref`` (dB re 1 uPa m), (n_band,) (``ship.speed_kn`` is not read)."""

    def source_levels(self, ship: Ship, bands: BandSet = STANDARD_BANDS) -> ShipSourceLevels:
        """``ship``'s levels in ``bands`` at any speed (``ship.speed_kn`` is not read)."""
        reference = np.array(self.reference_band_levels_db(ship, bands), dtype=float)
        reference.setflags(write=False)
        return ShipSourceLevels(
            model=self.name,
            bands=bands,
            reference_band_db=reference,
            reference_speed_kn=float(self.reference_speed_kn(ship)),
            speed_exponent=int(self.speed_exponent),
            assumed_inputs=ship.assumed_inputs(self.inputs),
        )
