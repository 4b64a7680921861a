"""Full-wave low bands, rays above: adiabatic modes below a crossover band, Bellhop from it up.

Noise-mapping practice in shallow water (e.g. JASCO's MONM: a parabolic
equation at low frequency, Bellhop above) splits the spectrum where rays stop
being good enough. Here the split is by band: every band whose nominal centre
is below ``crossover_hz`` is computed by
:class:`~mute_console.acoustics.propagation.adiabatic_modes.AdiabaticModesModel`,
every other band by
:class:`~mute_console.acoustics.propagation.bellhop_arrivals.BellhopMultiBandModel`
(one beam fan for all of them). A band's TL does not depend on the other bands
asked for with it, in either model, so a hybrid table's ray bands equal those of
a plain Bellhop table with the same options. ``docs/propagation_modes.md`` has
the measurements behind the default crossover (100 Hz).

Options: ``crossover_hz`` (100 Hz); options starting with ``modes_`` go to the
modes model without the prefix (``modes_frequencies_per_band``,
``modes_max_phase_speed_m_s``, ...); every other option goes to Bellhop
(``beams``, ``method``, ``fan_split_deg``, ...).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.absorption import AbsorptionFormula
from mute_console.acoustics.bands import BandSet
from mute_console.acoustics.propagation.adiabatic_modes import AdiabaticModesModel
from mute_console.acoustics.propagation.base import (
    Interference,
    InvalidEnvironmentError,
    MultiBandPropagationModel,
    RadialEnvironment,
    as_request,
    register_model,
)
from mute_console.acoustics.propagation.bellhop_arrivals import BellhopMultiBandModel

MODES_PREFIX = "modes_"


@register_model
class ModesBellhopModel(MultiBandPropagationModel):
    """Adiabatic modes for the bands below ``crossover_hz`` (Hz), Bellhop (arrivals) for the rest."""

    name = "modes-bellhop"

    def __init__(self, crossover_hz: float = 100.0, **options: Any) -> None:
        if not 10.0 <= float(crossover_hz) <= 20000.0:
            raise InvalidEnvironmentError("crossover_hz must be in 10-20000 Hz")
        self.crossover_hz = float(crossover_hz)
        modes = {k[len(MODES_PREFIX) :]: v for k, v in options.items() if k.startswith(MODES_PREFIX)}
        rays = {k: v for k, v in options.items() if not k.startswith(MODES_PREFIX)}
        self.modes = AdiabaticModesModel(**modes)
        self.rays = BellhopMultiBandModel(**rays)

    def low_band_mask(self, bands: BandSet) -> NDArray[np.bool_]:
        """True for the bands the modes compute (nominal centre below the crossover)."""
        return np.asarray(bands.nominal_hz) < self.crossover_hz - 1e-9

    def transmission_loss(
        self,
        env: RadialEnvironment,
        frequencies_hz: ArrayLike,
        ranges_m: ArrayLike,
        depths_m: ArrayLike,
        *,
        mode: Interference = "coherent",
        volume_absorption: bool = True,
        band_edges_hz: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Single-frequency TL (dB) ``[n_freq, n_depth, n_range]``: modes below the crossover, Bellhop above.

        Below the crossover the field is the modes' coherent one whatever
        ``mode`` asks for (a modal sum has no ray notion of coherence).
        """
        f, r, z = as_request(frequencies_hz, ranges_m, depths_m)
        low = f < self.crossover_hz
        out = np.empty((f.size, z.size, r.size))
        edges = None if band_edges_hz is None else np.asarray(band_edges_hz, dtype=float)
        if low.any():
            out[low] = self.modes.transmission_loss(
                env, f[low], r, z, mode="coherent", volume_absorption=volume_absorption
            )
        if (~low).any():
            out[~low] = self.rays.transmission_loss(
                env, f[~low], r, z, mode=mode, volume_absorption=volume_absorption,
                band_edges_hz=None if edges is None else edges[~low],
            )  # fmt: skip
        return out

    def band_transmission_loss(
        self,
        env: RadialEnvironment,
        bands: BandSet,
        ranges_m: ArrayLike,
        depths_m: ArrayLike,
        *,
        mode: Interference = "image",
        frequencies_per_band: int = 1,
        absorption: AbsorptionFormula = "francois-garrison",
    ) -> NDArray[np.float64]:
        """Band TL (dB) ``[n_band, n_depth, n_range]``; ``frequencies_per_band`` goes to Bellhop.

        The modes always average over their own ``frequencies_per_band``
        frequencies per band (a modal band level needs several).
        """
        _, r, z = as_request(bands.centre_hz, ranges_m, depths_m)
        low = self.low_band_mask(bands)
        out = np.empty((len(bands), z.size, r.size))
        if low.any():
            out[low] = self.modes.band_transmission_loss(
                env, BandSet(index=bands.index[low]), r, z,
                mode="coherent", frequencies_per_band=1, absorption=absorption,
            )  # fmt: skip
        if (~low).any():
            out[~low] = self.rays.band_transmission_loss(
                env, BandSet(index=bands.index[~low]), r, z,
                mode=mode, frequencies_per_band=frequencies_per_band, absorption=absorption,
            )  # fmt: skip
        return out

    def describe(self) -> dict[str, Any]:
        """The model's options (JSON-ready)."""
        return {
            "crossover_hz": self.crossover_hz,
            "modes": self.modes.describe(),
            "rays": getattr(self.rays, "describe", lambda: {})(),
        }
