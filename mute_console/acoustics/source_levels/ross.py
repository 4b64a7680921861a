"""Ross (1976) merchant-ship propeller-cavitation source-level model.

Source: D. Ross (1976), *Mechanics of Underwater Noise*, Pergamon, New York
(ch. 8, merchant-ship radiated noise); the same relation is quoted by Urick,
*Principles of Underwater Sound*.

Inputs: speed ``U`` (kn) and displacement ``DT`` (t). Ross gives the level of
all noise above 100 Hz (dB re 1 uPa m)::

    L(>100 Hz) = 112 + 50 log10(U / 10 kn) + 15 log10(DT / 1 t)

with a cavitation spectrum falling at 6 dB per octave (20 dB per decade) above
100 Hz. A density ``A / f^2`` whose integral from 100 Hz to infinity equals
``L(>100 Hz)`` gives the spectral density level (dB re 1 uPa^2 m^2/Hz)::

    L(f) = L(>100 Hz) + 20 - 20 log10(f / 1 Hz)          f >= 100 Hz

Ross's relation says nothing below 100 Hz. This implementation holds the density
at its 100 Hz value for f < 100 Hz (a flat plateau): an assumption of MUTE, not
of Ross, made so the 12.5-80 Hz bands are populated for the comparison figure.
Displacement defaults to :data:`~mute_console.acoustics.source_levels.ship.COMPARISON_DEFAULTS`
when the ship does not give it.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.bands import STANDARD_BANDS, BandSet, band_level_from_density
from mute_console.acoustics.source_levels.base import as_frequency
from mute_console.acoustics.source_levels.separable import SpeedSeparableModel
from mute_console.acoustics.source_levels.ship import Ship

REFERENCE_SPEED_KN = 10.0
"""Reference speed of the speed term (kn)."""
LOWEST_VALID_HZ = 100.0
"""Ross's relation covers f >= 100 Hz; below, the density is held at its 100 Hz value."""


def level_above_100hz_db(speed_kn: ArrayLike, displacement_t: float) -> NDArray[np.float64]:
    """Ross's level of everything above 100 Hz (dB re 1 uPa m): 112 + 50 log10(U/10) + 15 log10(DT)."""
    v = np.asarray(speed_kn, dtype=float)
    return 112.0 + 50.0 * np.log10(v / REFERENCE_SPEED_KN) + 15.0 * np.log10(displacement_t)


def density_db(speed_kn: ArrayLike, displacement_t: float, frequency_hz: ArrayLike) -> NDArray[np.float64]:
    """Ross spectral density level (dB re 1 uPa^2 m^2/Hz); broadcasts speed (kn) against frequency (Hz)."""
    f = np.maximum(as_frequency(frequency_hz), LOWEST_VALID_HZ)
    shape = 20.0 - 20.0 * np.log10(f)
    total = level_above_100hz_db(speed_kn, displacement_t)
    return total[..., np.newaxis] + shape if np.ndim(frequency_hz) else total + shape


class RossModel(SpeedSeparableModel):
    """Ross (1976): speed (kn) and displacement (t); speed-separable with ``50 log10(U / 10 kn)``."""

    name: ClassVar[str] = "ross"
    title: ClassVar[str] = "Ross (1976)"
    reference: ClassVar[str] = "Ross (1976), Mechanics of Underwater Noise, ch. 8"
    inputs: ClassVar[tuple[str, ...]] = ("speed_kn", "displacement_t")
    speed_exponent: ClassVar[int] = 5

    def density_db(self, ship: Ship, frequency_hz: ArrayLike) -> NDArray[np.float64]:
        """Ross spectral density level (dB re 1 uPa^2 m^2/Hz) of ``ship`` at ``frequency_hz`` (Hz)."""
        return density_db(ship.speed_kn, float(ship.value("displacement_t")), frequency_hz)

    def reference_speed_kn(self, ship: Ship) -> float:
        """Ross's reference speed, 10 kn, for every ship."""
        return REFERENCE_SPEED_KN

    def reference_band_levels_db(self, ship: Ship, bands: BandSet = STANDARD_BANDS) -> NDArray[np.float64]:
        """Band levels at 10 kn (dB re 1 uPa m) with the ship's displacement (t)."""
        density = density_db(REFERENCE_SPEED_KN, float(ship.value("displacement_t")), bands.centre_hz)
        return band_level_from_density(density, bands)
