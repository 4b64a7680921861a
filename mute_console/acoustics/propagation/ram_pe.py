"""RAM parabolic equation (split-step Pade, Collins 1993): the full-wave model for the low bands.

Runs ``easypyram`` (a numba port of Collins' RAM 1.5) on a radial: the
range-dependent bathymetry of the radial, the depth-only sound-speed profile,
a fluid half-space seabed (compressional speed, density, attenuation in
dB/wavelength; RAM has no shear) under a pressure-release surface, a point
source at the radial's source depth. The field is single frequency and
coherent: it carries every interference effect, including the surface images
at both ends, and the seabed's modal cut-off that rays miss.

Band TL (:meth:`RamPEModel.band_transmission_loss`) is the intensity mean of
the coherent field at ``frequencies_per_band`` frequencies spread evenly over
each band (the same average the KRAKEN reference uses), plus band-averaged
volume absorption over the horizontal range. ``mode`` ``"coherent"`` and
``"image"`` both mean this band average (the two-ended surface-image physics is
in the field itself); ``"incoherent"`` and ``"semicoherent"`` are ray notions and
are refused.

Grid: ``dr = range_step_wavelengths * lambda``, ``dz = min(depth_step_wavelengths
* lambda, max_depth_step_m)`` (``lambda = c0 / f``, ``c0`` the mean water
sound speed), absorbing sponge ``sponge_wavelengths`` thick below the seabed,
``n_pade`` Pade terms. Receivers are read from the grid by linear interpolation
of the complex field in depth (zero at the surface) and of intensity in range;
receivers nearer than the first range step get the first step's TL with
spherical spreading back to their range. The cost grows as ``f^2`` (both
steps shrink with the wavelength); see ``docs/propagation_pe.md``.
"""

from __future__ import annotations

from time import process_time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.propagation.base import (
    CoherentBandModel,
    Interference,
    InvalidEnvironmentError,
    PropagationError,
    RadialEnvironment,
    as_request,
    radial_absorption_db,
    register_model,
)


@register_model
class RamPEModel(CoherentBandModel):
    """RAM split-step Pade parabolic equation (``easypyram``), coherent, range dependent.

    Options: ``n_pade`` Pade terms (8); ``range_step_wavelengths`` (0.5) and
    ``depth_step_wavelengths`` (0.05) grid steps in wavelengths;
    ``max_depth_step_m`` (0.5 m) cap on the depth step so that receivers 1-2 m
    below the surface are resolved; ``sponge_wavelengths`` (20) absorbing
    layer; ``frequencies_per_band`` (8) used by the band method when the caller
    asks for one frequency per band.
    """

    name = "ram-pe"

    def __init__(
        self,
        n_pade: int = 8,
        range_step_wavelengths: float = 0.5,
        depth_step_wavelengths: float = 0.05,
        max_depth_step_m: float = 0.5,
        sponge_wavelengths: float = 20.0,
        frequencies_per_band: int = 8,
    ) -> None:
        if not 1 <= n_pade <= 12:
            raise InvalidEnvironmentError("n_pade must be in 1-12")
        if not (range_step_wavelengths > 0 and depth_step_wavelengths > 0 and max_depth_step_m > 0):
            raise InvalidEnvironmentError("grid steps must be > 0")
        if not sponge_wavelengths > 0 or frequencies_per_band < 1:
            raise InvalidEnvironmentError("sponge_wavelengths must be > 0 and frequencies_per_band >= 1")
        self.n_pade = int(n_pade)
        self.range_step_wavelengths = float(range_step_wavelengths)
        self.depth_step_wavelengths = float(depth_step_wavelengths)
        self.max_depth_step_m = float(max_depth_step_m)
        self.sponge_wavelengths = float(sponge_wavelengths)
        self.frequencies_per_band = int(frequencies_per_band)
        self.last_cpu_s = 0.0
        """CPU time (s) of the PE runs of the last call."""

    # ------------------------------------------------------------------ one frequency

    def _field_tl(
        self, env: RadialEnvironment, frequency_hz: float, r: NDArray[np.float64], z: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Coherent TL (dB) ``[n_depth, n_range]`` at one frequency, no volume absorption."""
        from easypyram import PyRAM

        c0 = float(np.mean(env.ssp_speed_m_s))
        lam = c0 / frequency_hz
        dr = self.range_step_wavelengths * lam
        dz = min(self.depth_step_wavelengths * lam, self.max_depth_step_m)
        rmax = float(r[-1]) + 2.0 * dr
        sb = env.seabed
        bathy = np.column_stack([env.range_m, env.depth_m])
        start = process_time()
        try:
            res = PyRAM(
                freq=frequency_hz,
                zs=env.source_depth_m,
                zr=float(z[0]),
                z_ss=env.ssp_depth_m,
                rp_ss=np.array([0.0]),
                cw=env.ssp_speed_m_s[:, None],
                z_sb=np.array([0.0]),
                rp_sb=np.array([0.0]),
                cb=np.array([[sb.compressional_speed_m_s]]),
                rhob=np.array([[sb.density_g_cm3]]),
                attn=np.array([[sb.compressional_attenuation_db_per_wavelength]]),
                rbzb=bathy,
                rmax=rmax,
                dr=dr,
                dz=dz,
                np=self.n_pade,
                c0=c0,
                zmplt=max(float(z[-1]), float(env.max_depth_m)) + 2.0 * dz,
                lyrw=self.sponge_wavelengths,
            ).run()
        except (ValueError, IndexError, ZeroDivisionError) as exc:
            raise PropagationError(f"RAM PE failed at {frequency_hz:g} Hz", str(exc)) from None
        self.last_cpu_s += process_time() - start
        vz = np.concatenate([[0.0], res.depths])
        p = np.vstack([np.zeros((1, res.ranges.size), complex), res.pressure_grid])  # [nz + 1, nr]
        if z[-1] > vz[-1]:
            raise PropagationError(f"RAM PE grid stops at {vz[-1]:.1f} m, above the receiver at {z[-1]:g} m")
        # linear interpolation of the complex field in depth (p = 0 at the pressure-release surface)
        k = np.clip(np.searchsorted(vz, z) - 1, 0, vz.size - 2)
        w = ((z - vz[k]) / (vz[k + 1] - vz[k]))[:, None]
        pz = (1.0 - w) * p[k] + w * p[k + 1]  # [n_depth, nr]
        with np.errstate(divide="ignore"):
            intensity = np.abs(pz) ** 2 / res.ranges[None, :]  # |p|^2 re 1 m, cylindrical factor 1/r
        out = np.empty((z.size, r.size))
        near = r < res.ranges[0]
        for i in range(z.size):
            out[i] = np.interp(r, res.ranges, intensity[i])
        if near.any():
            slant0 = np.hypot(res.ranges[0], z - env.source_depth_m)
            slant = np.hypot(r[near][None, :], (z - env.source_depth_m)[:, None])
            out[:, near] = intensity[:, :1] * (slant0[:, None] / slant) ** 2
        with np.errstate(divide="ignore"):
            return -10.0 * np.log10(out)

    # ------------------------------------------------------------------ interface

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
        """Coherent TL (dB) ``[n_freq, n_depth, n_range]``, one PE run per frequency; NaN off-water.

        ``volume_absorption`` adds Francois-Garrison ``alpha(f)`` times the
        horizontal range. Only ``mode="coherent"`` (a PE field is coherent).
        """
        f, r, z = as_request(frequencies_hz, ranges_m, depths_m)
        if mode != "coherent":
            raise InvalidEnvironmentError(
                f"ram-pe computes the coherent field; mode {mode!r} is a ray notion (use 'coherent', "
                "or band_transmission_loss with 'coherent'/'image' for band averages)"
            )
        self.last_cpu_s = 0.0
        out = np.full((f.size, z.size, r.size), np.nan)
        inside = r <= env.max_range_m
        if not inside.any():
            return out
        r_in = r[inside]
        mask = env.water_mask(r_in, z)
        for i, freq in enumerate(f):
            tl = self._field_tl(env, float(freq), r_in, z)
            if volume_absorption:
                one = np.array([freq])
                tl = tl + radial_absorption_db(env, one, one, r_in, "francois-garrison")[0]
            out[i][:, inside] = np.where(mask, tl, np.nan)
        return out

    def describe(self) -> dict[str, Any]:
        """The model's options (JSON-ready)."""
        return {
            "n_pade": self.n_pade,
            "range_step_wavelengths": self.range_step_wavelengths,
            "depth_step_wavelengths": self.depth_step_wavelengths,
            "max_depth_step_m": self.max_depth_step_m,
            "sponge_wavelengths": self.sponge_wavelengths,
            "frequencies_per_band": self.frequencies_per_band,
        }
