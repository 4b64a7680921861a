"""Drive a TwinState by hand for the recording tests: a real baseline voyage and its exposure.

The ship sails the synthetic baseline of the small real twin case (30 NM out
of Vancouver, two whales, analytic TL; see ``sim_twin_case``) one exposure
sample at a time; the whales and their received levels and running SEL are
the planner's exposure model of that voyage. No Simulation and no planning:
the recorder and the replay are tested on their own.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sim_twin_case as case

from mute_console.acoustics.source_levels.jomopans_echo import band_levels_db
from mute_console.data.geo import utm_to_latlon
from mute_console.planning.baseline import baseline_voyage
from mute_console.planning.exposure import Exposure, VoyageSamples, sample_voyage
from mute_console.planning.plan import scenario_exposure
from mute_console.sim.state import ShipState, TwinState, WhalesState
from mute_console.voyage import Voyage
from mute_console.whales import WhaleTracks, whales_for_scenario


@dataclass(frozen=True)
class BaselineRun:
    """The baseline voyage of the test case, sampled, with the whales' exposure."""

    voyage: Voyage
    samples: VoyageSamples
    whales: WhaleTracks
    exposure: Exposure
    source_band_db: np.ndarray
    ids: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        return int(self.samples.times_s.size)

    def ship_state(self, i: int) -> ShipState:
        s = self.samples
        lat, lon = utm_to_latlon(*s.ship_xy_m[i])
        heading = float(self.voyage.headings_deg()[s.leg[i]])
        band = self.source_band_db[i]
        return ShipState(
            t_s=float(s.times_s[i]), x_m=float(s.ship_xy_m[i, 0]), y_m=float(s.ship_xy_m[i, 1]),
            lat=float(lat), lon=float(lon), heading_deg=heading, speed_kn=float(s.speed_kn[i]),
            source_band_db=band, source_level_db=float(10 * np.log10(np.sum(10 ** (band / 10)))),
        )  # fmt: skip

    def whales_state(self, i: int) -> WhalesState:
        xy = self.whales.xy_m[:, i]
        lat, lon = utm_to_latlon(xy[:, 0], xy[:, 1])
        e = self.exposure
        return WhalesState(
            t_s=float(self.samples.times_s[i]), ids=self.ids, xy_m=xy, lat=np.asarray(lat),
            lon=np.asarray(lon), depth_m=self.whales.depth_m[:, i], received_db=e.received_db[:, i],
            received_band_db=e.received_band_db[:, i], cumulative_sel_db=e.cumulative_sel_db[:, i],
        )  # fmt: skip


@lru_cache(maxsize=1)
def baseline_run() -> BaselineRun:
    scenario, env, field = case.scenario(), case.env(), case.field()
    voyage = baseline_voyage(scenario, env)
    samples = sample_voyage(voyage, 10)
    whales = whales_for_scenario(scenario, env, samples.times_s)
    exposure = scenario_exposure(scenario, samples, whales, field)
    source = band_levels_db(scenario.ship.je_class, samples.speed_kn, scenario.ship.length_m, field.bands)
    ids = tuple(f"W{i + 1}" for i in range(whales.n_whales))
    return BaselineRun(voyage, samples, whales, exposure, source, ids)


def drive(
    state: TwinState, steps: int | None = None, on_step: Callable[[int], None] | None = None
) -> BaselineRun:
    """Write the baseline run into ``state`` step by step (clock, ship, whales), like the twin does."""
    run = baseline_run()
    if state.scenario is None:
        state.set_scenario(case.scenario())
    for i in range(run.n_steps if steps is None else steps):
        state.set_clock(float(run.samples.times_s[i]))
        state.set_ship(run.ship_state(i))
        state.set_whales(run.whales_state(i))
        if on_step is not None:
            on_step(i)
    return run
