"""Whale depth below the surface: a two-part mixture matching the SRKW dive literature.

Facts (Baird, Dill & Hanson 1998, World Marine Mammal Science Conference
abstract; Baird, Hanson & Dill 2005, Can. J. Zool. 83:257, suction-cup
time-depth recorders on Southern and Northern Residents): resident killer
whales spend more than 70 % of their time in the top 20 m, dive to 100 m or
more occasionally, recorded maximum 201 m.

Model (depth of one whale, m, positive down):

* with probability ``shallow_fraction`` = 0.75: a truncated exponential on
  [``min_depth_m``, ``shallow_max_m``] = [1, 20] m with scale 8 m (most time
  near the surface: mean 7.1 m);
* otherwise: ``shallow_max_m`` + an exponential of scale 30 m, truncated at
  the recorded maximum 201 m; P(depth >= 100 m) = 0.25 * 6.7 % = 1.7 %
  ("occasionally"), P(depth >= 150 m) = 0.3 %.

The exponential scales (8 m, 30 m) are this project's choices: the papers give
the fractions and the extremes, not a fitted density. The minimum 1 m keeps
whales off the pressure-release surface (where any TL model gives a null).
Sampled depths are then clipped to ``max_depth_m`` (the TL table's depth
range, default 100 m) and to the local seabed minus ``bottom_clearance_m``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.errors import MuteError

DEFAULT_MAX_DEPTH_M = 100.0
"""Default clip (m): the depth range of the transmission-loss table."""

BOTTOM_CLEARANCE_M = 1.0
"""A whale stays at least this far (m) above the local seabed."""


def _trunc_exp(u: NDArray[np.float64], lo: float, hi: float, scale: float) -> NDArray[np.float64]:
    """Inverse CDF of an exponential of ``scale`` (m) starting at ``lo`` and truncated at ``hi`` (m)."""
    mass = -np.expm1(-(hi - lo) / scale)
    return lo - scale * np.log1p(-u * mass)


def _trunc_exp_sf(d: float, lo: float, hi: float, scale: float) -> float:
    """P(depth >= d) for :func:`_trunc_exp`."""
    if d <= lo:
        return 1.0
    if d >= hi:
        return 0.0
    return float((np.exp(-(d - lo) / scale) - np.exp(-(hi - lo) / scale)) / -np.expm1(-(hi - lo) / scale))


@dataclass(frozen=True)
class DepthModel:
    """Mixture depth distribution of SRKW (m); see the module docstring for parameters and sources."""

    shallow_fraction: float = 0.75
    min_depth_m: float = 1.0
    shallow_max_m: float = 20.0
    shallow_scale_m: float = 8.0
    deep_scale_m: float = 30.0
    max_recorded_m: float = 201.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.shallow_fraction <= 1.0:
            raise MuteError(f"depth model: shallow_fraction must be in [0, 1], got {self.shallow_fraction}")
        if not 0.0 <= self.min_depth_m < self.shallow_max_m < self.max_recorded_m:
            raise MuteError("depth model: need 0 <= min_depth_m < shallow_max_m < max_recorded_m")
        if self.shallow_scale_m <= 0.0 or self.deep_scale_m <= 0.0:
            raise MuteError("depth model: exponential scales must be positive")

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` unclipped depths (m)."""
        shallow = rng.random(n) < self.shallow_fraction
        u = rng.random(n)
        d_shallow = _trunc_exp(u, self.min_depth_m, self.shallow_max_m, self.shallow_scale_m)
        d_deep = _trunc_exp(u, self.shallow_max_m, self.max_recorded_m, self.deep_scale_m)
        return np.where(shallow, d_shallow, d_deep)

    def fraction_deeper(self, depth_m: float) -> float:
        """P(depth >= ``depth_m``) of the unclipped mixture."""
        lo, mid, hi = self.min_depth_m, self.shallow_max_m, self.max_recorded_m
        p = self.shallow_fraction
        return p * _trunc_exp_sf(depth_m, lo, mid, self.shallow_scale_m) + (1 - p) * _trunc_exp_sf(
            depth_m, mid, hi, self.deep_scale_m
        )

    def pdf(self, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Probability density (1/m) of the unclipped mixture at ``depth_m``."""
        d = np.asarray(depth_m, dtype=float)
        lo, mid, hi = self.min_depth_m, self.shallow_max_m, self.max_recorded_m
        ps = np.where(
            (d >= lo) & (d <= mid),
            np.exp(-(d - lo) / self.shallow_scale_m)
            / (self.shallow_scale_m * -np.expm1(-(mid - lo) / self.shallow_scale_m)),
            0.0,
        )
        pd = np.where(
            (d > mid) & (d <= hi),
            np.exp(-(d - mid) / self.deep_scale_m)
            / (self.deep_scale_m * -np.expm1(-(hi - mid) / self.deep_scale_m)),
            0.0,
        )
        return self.shallow_fraction * ps + (1 - self.shallow_fraction) * pd

    def summary(self) -> dict[str, Any]:
        """Parameters and headline fractions (for JSON output)."""
        return {
            **asdict(self),
            "fraction_top_20m": 1.0 - self.fraction_deeper(20.0),
            "fraction_deeper_100m": self.fraction_deeper(100.0),
            "source": "Baird, Dill & Hanson 1998; Baird, Hanson & Dill 2005 (Can. J. Zool. 83:257)",
        }


SRKW_DEPTH = DepthModel()
"""The default SRKW depth model."""


def clip_depth(
    depth_m: ArrayLike,
    seabed_m: ArrayLike,
    max_depth_m: float | None = None,
    min_depth_m: ArrayLike = SRKW_DEPTH.min_depth_m,
    bottom_clearance_m: float = BOTTOM_CLEARANCE_M,
) -> NDArray[np.float64]:
    """Depth(s) (m) clipped to ``max_depth_m`` and ``seabed_m - bottom_clearance_m``, >= ``min_depth_m``."""
    d = np.asarray(depth_m, dtype=float)
    if max_depth_m is not None:
        d = np.minimum(d, float(max_depth_m))
    floor_ = np.nan_to_num(np.asarray(seabed_m, dtype=float), nan=np.inf) - bottom_clearance_m
    return np.maximum(np.minimum(d, floor_), min_depth_m)


def depth_over_seabed(preferred_m: ArrayLike, seabed_m: ArrayLike) -> NDArray[np.float64]:
    """Where a whale (or a receiver standing for one) at ``preferred_m`` (m) is, over ``seabed_m`` (m).

    The shallow-water rule of the whole project: the preferred depth, moved up
    where the local seabed is shallower, to ``BOTTOM_CLEARANCE_M`` (1 m) above
    it, but no shallower than 1 m (:data:`SRKW_DEPTH` minimum) unless the
    preferred depth is: ``max(min(z, seabed - 1 m), min(z, 1 m))``. A NaN
    seabed (off the grid) leaves the depth as it is.
    """
    pref = np.asarray(preferred_m, dtype=float)
    return clip_depth(pref, seabed_m, min_depth_m=np.minimum(pref, SRKW_DEPTH.min_depth_m))
