"""Whale noise exposure of a voyage: received levels, SEL per whale and the objective J_s.

The voyage is sampled at ``substeps`` points per leg (mid-points of equal
sub-intervals, so each sample stands for ``dt / substeps`` seconds). At each
sample the ship's band source level at the leg speed (a speed-separable
source-level model, JOMOPANS-ECHO by default), minus the
band TL to each whale from a :class:`TransmissionLossField`, plus an optional
auditory weighting, gives the received band levels; the broadband level is
their power sum and the SEL integrates it over time (see
:mod:`mute_console.acoustics.metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics import metrics
from mute_console.acoustics.source_levels import DEFAULT_MODEL, ship_source_levels
from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.acoustics.weighting import weighting_db
from mute_console.voyage import Voyage


@dataclass(frozen=True)
class VoyageSamples:
    """Exposure sample points of a voyage (``m = n_legs * substeps``)."""

    times_s: NDArray[np.float64]
    """Sample times (s from departure), shape (m,)."""
    dt_s: NDArray[np.float64]
    """Duration each sample stands for (s), shape (m,)."""
    ship_xy_m: NDArray[np.float64]
    """Ship position (UTM m), shape (m, 2)."""
    speed_kn: NDArray[np.float64]
    """Ship speed (kn), shape (m,)."""
    leg: NDArray[np.int_]
    """Index of the leg each sample belongs to, shape (m,)."""


def sample_fractions(substeps: int) -> NDArray[np.float64]:
    """Where a leg's exposure samples sit, as fractions of the leg: ``(k + 1/2) / substeps``, (substeps,)."""
    if substeps < 1:
        raise ValueError("substeps must be >= 1")
    return (np.arange(substeps) + 0.5) / substeps


def sample_times_s(leg_start_s: ArrayLike, leg_duration_s: ArrayLike, substeps: int) -> NDArray[np.float64]:
    """Exposure sample times (s): the centres of ``substeps`` equal sub-intervals of every leg.

    ``leg_start_s`` (n_legs,) (s) and ``leg_duration_s`` (s, one value or (n_legs,));
    the result is leg by leg, (n_legs * substeps,).
    """
    t0 = np.asarray(leg_start_s, dtype=float)
    dt = np.broadcast_to(np.asarray(leg_duration_s, dtype=float), t0.shape)
    return (t0[:, None] + dt[:, None] * sample_fractions(substeps)[None, :]).ravel()


def sample_voyage(voyage: Voyage, substeps: int = 10) -> VoyageSamples:
    """Sample points at the centres of ``substeps`` equal sub-intervals of every leg."""
    frac = sample_fractions(substeps)  # (k,)
    t0, t1 = voyage.times_s[:-1], voyage.times_s[1:]
    p0, p1 = voyage.xy_m[:-1], voyage.xy_m[1:]
    times = sample_times_s(t0, t1 - t0, substeps)
    xy = (p0[:, None, :] + (p1 - p0)[:, None, :] * frac[None, :, None]).reshape(-1, 2)
    dt = np.repeat(np.diff(voyage.times_s) / substeps, substeps)
    return VoyageSamples(
        times_s=times,
        dt_s=dt,
        ship_xy_m=xy,
        speed_kn=np.repeat(voyage.speeds_kn, substeps),
        leg=np.repeat(np.arange(voyage.n_legs), substeps),
    )


@dataclass(frozen=True)
class Exposure:
    """Received levels and SEL of every whale over a voyage."""

    times_s: NDArray[np.float64]
    """Sample times (s), shape (m,)."""
    received_band_db: NDArray[np.float64]
    """Received band levels (dB re 1 uPa), shape (n_whale, m, n_band)."""
    received_db: NDArray[np.float64]
    """Broadband received level (dB re 1 uPa), shape (n_whale, m)."""
    sel_db: NDArray[np.float64]
    """SEL per whale (dB re 1 uPa^2 h), shape (n_whale,)."""
    cumulative_sel_db: NDArray[np.float64]
    """Running SEL per whale (dB re 1 uPa^2 h), shape (n_whale, m)."""

    @property
    def j_s_db(self) -> float:
        """J_s: mean SEL over whales (dB re 1 uPa^2 h)."""
        return float(metrics.mean_sel_db(self.sel_db))


def voyage_exposure(
    samples: VoyageSamples,
    ship_class: str,
    length_m: float,
    whale_xy_m: ArrayLike,
    whale_depth_m: ArrayLike,
    field: TransmissionLossField,
    weighting: str = "none",
    *,
    source_model: str = DEFAULT_MODEL,
) -> Exposure:
    """Exposure of whales at ``whale_xy_m`` (n_whale, m, 2) / ``whale_depth_m`` (n_whale, m) (m).

    The ship (``ship_class``, ``length_m`` in m) radiates as the speed-separable
    ``source_model`` gives.
    """
    wxy = np.asarray(whale_xy_m, dtype=float)
    wz = np.asarray(whale_depth_m, dtype=float)
    m = samples.times_s.size
    if wxy.ndim != 3 or wxy.shape[1:] != (m, 2) or wz.shape != wxy.shape[:2]:
        raise ValueError(
            f"whale arrays must be (n_whale, {m}, 2) and (n_whale, {m}); got {wxy.shape}, {wz.shape}"
        )
    levels = ship_source_levels(ship_class, length_m, field.bands, source_model)
    source = levels.band_levels_db(samples.speed_kn)  # (m, n_band)
    tl = field.tl_db(samples.ship_xy_m[None, :, :], wxy, wz)  # (n_whale, m, n_band)
    band = source[None, :, :] - tl + weighting_db(weighting, field.bands.centre_hz)
    broadband = metrics.broadband_db(band)
    return Exposure(
        times_s=samples.times_s,
        received_band_db=band,
        received_db=broadband,
        sel_db=metrics.sel_db(broadband, samples.dt_s[None, :]),
        cumulative_sel_db=metrics.cumulative_sel_db(broadband, samples.dt_s[None, :]),
    )
