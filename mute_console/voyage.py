"""A voyage: a track of fixed-duration legs, each sailed at one speed.

The shared representation of every voyage in the product (AIS baseline,
synthetic baseline, optimised plan, simulated run). Positions are in the
project's metric frame (UTM zone 10N, m); times in s from departure; speeds
in kn over ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mute_console.data.geo import KNOT_M_S as KN_M_S
from mute_console.data.geo import METRES_PER_NM as NM_M
from mute_console.data.geo import polyline_length_m


@dataclass(frozen=True)
class Voyage:
    """Legs ``i = 0..n-1`` run from ``times_s[i]`` to ``times_s[i+1]`` at ``speeds_kn[i]``."""

    times_s: NDArray[np.float64]
    """Leg boundary times (s from departure), shape (n+1,)."""
    xy_m: NDArray[np.float64]
    """Ship position at each leg boundary, UTM 10N (m), shape (n+1, 2)."""
    speeds_kn: NDArray[np.float64]
    """Speed over ground on each leg (kn), shape (n,)."""
    label: str = "voyage"
    synthetic: bool = False
    """True when the voyage is synthesised, not a recorded track."""
    notes: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.speeds_kn.shape[0]
        if self.times_s.shape != (n + 1,) or self.xy_m.shape != (n + 1, 2):
            raise ValueError(
                f"voyage arrays disagree: {n} speeds, {self.times_s.shape} times, {self.xy_m.shape} positions"
            )

    @property
    def n_legs(self) -> int:
        return int(self.speeds_kn.shape[0])

    @property
    def leg_duration_s(self) -> NDArray[np.float64]:
        return np.diff(self.times_s)

    @property
    def eta_h(self) -> float:
        """Voyage duration (h)."""
        return float(self.times_s[-1] - self.times_s[0]) / 3600.0

    @property
    def tdt_nm(self) -> float:
        """Total distance travelled: sum of speed x leg duration (NM)."""
        return float(np.sum(self.speeds_kn * KN_M_S * self.leg_duration_s)) / NM_M

    @property
    def track_length_nm(self) -> float:
        """Length of the polyline through the leg boundary positions (NM)."""
        return polyline_length_m(self.xy_m) / NM_M

    def leg_midpoints_m(self) -> NDArray[np.float64]:
        """Mid-leg positions (m), shape (n, 2)."""
        return 0.5 * (self.xy_m[:-1] + self.xy_m[1:])

    def headings_deg(self) -> NDArray[np.float64]:
        """Course of each leg, degrees clockwise from grid north, shape (n,)."""
        d = np.diff(self.xy_m, axis=0)
        return np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0
