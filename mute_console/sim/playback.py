"""Scrub a planned voyage: the ship, the whales and their exposure at any time, fast.

:meth:`Playback.from_plan` precomputes everything from a
:class:`~mute_console.planning.plan.Plan` (the optimal voyage, or the baseline
with ``which="baseline"``) so that :meth:`Playback.at` is a few array
look-ups:

* the ship is on the voyage at ``t`` (linear between leg boundaries) with
  the leg's speed (kn), course (deg true) and source level (dB re 1 uPa m);
* the whales are on the plan's tracks (linear between track times, held
  beyond the ends);
* received levels (dB re 1 uPa) are the plan's exposure samples, linear in
  dB between sample times and held beyond the ends;
* the cumulative SEL (dB re 1 uPa^2 h) is the plan's cumulative energy,
  linear in time between sample times from zero at departure, so at a sample
  time it equals the plan's (and the live twin's) cumulative SEL there.

With ``field`` the exposure is recomputed in that field (same models);
without it the plan's own exposure is used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.bands import power_sum_db
from mute_console.acoustics.source_levels import ship_source_levels
from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.data.geo import utm_to_latlon
from mute_console.errors import MuteError
from mute_console.planning.exposure import Exposure, sample_voyage
from mute_console.planning.plan import SUBSTEPS, Plan, scenario_exposure
from mute_console.sim.meter import energy_to_sel_db
from mute_console.sim.ship_agent import true_courses_deg
from mute_console.sim.state import ShipState, WhalesState
from mute_console.voyage import Voyage
from mute_console.whales.ids import whale_ids
from mute_console.whales.motion import WhaleTracks


def _lerp_index(times: NDArray[np.float64], t: float) -> tuple[int, float]:
    """Segment index ``i`` and weight ``w`` so that ``t ~ times[i] (1-w) + times[i+1] w``, clamped."""
    n = times.size
    if n == 1 or t <= times[0]:
        return 0, 0.0
    if t >= times[-1]:
        return n - 2, 1.0
    i = int(np.searchsorted(times, t, side="right")) - 1
    return i, float((t - times[i]) / (times[i + 1] - times[i]))


@dataclass(frozen=True)
class Playback:
    """A planned voyage, precomputed for :meth:`at` (build with :meth:`from_plan`)."""

    which: str
    voyage: Voyage
    ids: tuple[str, ...]
    # ship, per leg boundary / leg
    _lat: NDArray[np.float64]
    _lon: NDArray[np.float64]
    _course: NDArray[np.float64]
    _band_sl: NDArray[np.float64]
    _sl: NDArray[np.float64]
    # whales, per track time
    _track_t: NDArray[np.float64]
    _track_xy: NDArray[np.float64]
    _track_lat: NDArray[np.float64]
    _track_lon: NDArray[np.float64]
    _track_depth: NDArray[np.float64]
    # exposure, per sample time (whale axis last for cheap row interpolation)
    _sample_t: NDArray[np.float64]
    _rl: NDArray[np.float64]
    _rl_band: NDArray[np.float64]
    _energy_t: NDArray[np.float64]
    _energy: NDArray[np.float64]

    @classmethod
    def from_plan(
        cls,
        plan: Plan,
        field: TransmissionLossField | None = None,
        which: Literal["optimal", "baseline"] = "optimal",
    ) -> Playback:
        """Precompute the ``which`` voyage of ``plan`` (exposure recomputed in ``field`` if given)."""
        if which not in ("optimal", "baseline"):
            raise MuteError(f"playback of {which!r}: choose 'optimal' or 'baseline'")
        voyage: Voyage = plan.optimal if which == "optimal" else plan.baseline
        exposure: Exposure = plan.optimal_exposure if which == "optimal" else plan.baseline_exposure
        tracks: WhaleTracks = plan.whales
        samples = sample_voyage(voyage, SUBSTEPS)
        if field is not None or exposure.times_s.shape != samples.times_s.shape:
            field_ = field
            if field_ is None:
                raise MuteError("the plan's exposure does not match its voyage's samples; pass a field")
            from mute_console.planning.speed.whales import whales_from_tracks

            wxy, wz = whales_from_tracks(tracks)(samples.times_s)
            exposure = scenario_exposure(
                plan.scenario,
                samples,
                WhaleTracks(
                    samples.times_s, wxy, wz, np.zeros_like(wxy), tracks.motion, tracks.avoidance_events
                ),
                field_,
            )
        ship = plan.scenario.ship
        bands_n = exposure.received_band_db.shape[-1]
        bands = field.bands if field is not None else None
        if bands is None:
            from mute_console.acoustics.bands import STANDARD_BANDS

            bands = STANDARD_BANDS
        if len(bands.centre_hz) != bands_n:
            raise MuteError("the plan's exposure has another band set than the field's; pass the field")
        band_sl = ship_source_levels(ship.je_class, ship.length_m, bands).band_levels_db(voyage.speeds_kn)
        lat, lon = utm_to_latlon(voyage.xy_m[:, 0], voyage.xy_m[:, 1])
        t_lat, t_lon = tracks.latlon()
        energy = 10.0 ** (exposure.received_db / 10.0) * samples.dt_s[None, :]  # (n_whale, m)
        cum = np.cumsum(energy, axis=1)
        names = tracks.info.get("ids")
        ids = tuple(names) if names else whale_ids(tracks.n_whales)
        return cls(
            which=which,
            voyage=voyage,
            ids=ids,
            _lat=np.asarray(lat, float),
            _lon=np.asarray(lon, float),
            _course=true_courses_deg(voyage),
            _band_sl=band_sl,
            _sl=power_sum_db(band_sl, axis=-1),
            _track_t=np.asarray(tracks.times_s, float),
            _track_xy=np.moveaxis(tracks.xy_m, 1, 0).copy(),  # (n_time, n_whale, 2)
            _track_lat=np.asarray(t_lat, float).T.copy(),
            _track_lon=np.asarray(t_lon, float).T.copy(),
            _track_depth=tracks.depth_m.T.copy(),
            _sample_t=samples.times_s.copy(),
            _rl=exposure.received_db.T.copy(),  # (m, n_whale)
            _rl_band=np.moveaxis(exposure.received_band_db, 1, 0).copy(),  # (m, n_whale, n_band)
            _energy_t=np.r_[voyage.times_s[0], samples.times_s],
            _energy=np.vstack([np.zeros((1, energy.shape[0])), cum.T]),  # (m + 1, n_whale)
        )

    @property
    def start_s(self) -> float:
        return float(self.voyage.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.voyage.times_s[-1])

    @property
    def sample_times_s(self) -> NDArray[np.float64]:
        """The plan's exposure sample times (s)."""
        return self._sample_t

    def at(self, t_s: float) -> tuple[ShipState, WhalesState]:
        """Ship and whales at ``t_s`` (s from departure; clamped to the voyage)."""
        v = self.voyage
        t = float(np.clip(t_s, self.start_s, self.end_s))
        i, w = _lerp_index(v.times_s, t)
        leg = min(i, v.n_legs - 1)
        x0, x1 = v.xy_m[i], v.xy_m[i + 1]
        xy = x0 + (x1 - x0) * w
        ship = ShipState(
            t_s=t,
            x_m=float(xy[0]),
            y_m=float(xy[1]),
            lat=float(self._lat[i] + (self._lat[i + 1] - self._lat[i]) * w),
            lon=float(self._lon[i] + (self._lon[i + 1] - self._lon[i]) * w),
            heading_deg=float(self._course[leg]),
            speed_kn=float(v.speeds_kn[leg]),
            source_band_db=self._band_sl[leg],
            source_level_db=float(self._sl[leg]),
        )
        k, u = _lerp_index(self._track_t, t)
        k1 = min(k + 1, self._track_t.size - 1)

        def track(a: NDArray[np.float64]) -> NDArray[np.float64]:
            return a[k] + (a[k1] - a[k]) * u

        j, s = _lerp_index(self._sample_t, t)
        j1 = min(j + 1, self._sample_t.size - 1)
        e, r = _lerp_index(self._energy_t, t)
        energy = self._energy[e] + (self._energy[e + 1] - self._energy[e]) * r
        whales = WhalesState(
            t_s=t,
            ids=self.ids,
            xy_m=track(self._track_xy),
            lat=track(self._track_lat),
            lon=track(self._track_lon),
            depth_m=track(self._track_depth),
            received_db=self._rl[j] + (self._rl[j1] - self._rl[j]) * s,
            received_band_db=self._rl_band[j] + (self._rl_band[j1] - self._rl_band[j]) * s,
            cumulative_sel_db=energy_to_sel_db(energy),
            detected=tuple(False for _ in self.ids),
        )
        return ship, whales
