"""Playback of a planned voyage: exact at the plan's samples, consistent with the live twin."""

from __future__ import annotations

import numpy as np
import pytest
import sim_twin_case as case

from mute_console.data.geo import utm_to_latlon
from mute_console.planning.exposure import sample_voyage
from mute_console.planning.plan import SUBSTEPS
from mute_console.sim.playback import Playback
from mute_console.sim.runner import Simulation
from mute_console.sim.state import TwinState


def test_playback_matches_the_plan_at_its_samples() -> None:
    plan = case.plan()
    pb = Playback.from_plan(plan)
    samples = sample_voyage(plan.optimal, SUBSTEPS)
    exp = plan.optimal_exposure
    for k in (0, 7, 99, samples.times_s.size - 1):
        ship, whales = pb.at(float(samples.times_s[k]))
        assert (ship.x_m, ship.y_m) == pytest.approx(tuple(samples.ship_xy_m[k]), abs=1e-6)
        assert ship.speed_kn == pytest.approx(samples.speed_kn[k])
        lat, lon = utm_to_latlon(ship.x_m, ship.y_m)
        assert abs(ship.lat - float(lat)) < 1e-5 and abs(ship.lon - float(lon)) < 1e-5
        np.testing.assert_allclose(whales.xy_m, plan.whales.xy_m[:, k], atol=1e-6)
        np.testing.assert_allclose(whales.received_db, exp.received_db[:, k], atol=1e-9)
        np.testing.assert_allclose(whales.received_band_db, exp.received_band_db[:, k], atol=1e-9)
        np.testing.assert_allclose(whales.cumulative_sel_db, exp.cumulative_sel_db[:, k], atol=1e-9)
    _, end = pb.at(pb.end_s + 100.0)  # clamped to the arrival
    np.testing.assert_allclose(end.cumulative_sel_db, exp.sel_db, atol=1e-9)
    _, start = pb.at(0.0)
    assert np.all(np.isneginf(start.cumulative_sel_db))
    sel = [pb.at(t)[1].cumulative_sel_db[0] for t in np.linspace(60.0, pb.end_s, 50)]
    assert np.all(np.diff(sel) > 0)


def test_playback_equals_the_live_twin_and_recomputes_in_a_field() -> None:
    plan = case.plan()
    pb = Playback.from_plan(plan, field=case.field())
    state = TwinState()
    sim = Simulation(state, case.scenario(), env=case.env(), field=case.field(), plan=plan)
    for _ in range(37):
        sim.step()
    ship, whales = pb.at(state.clock)
    assert ship.x_m == pytest.approx(state.ship.x_m, abs=1e-6)
    assert ship.heading_deg == pytest.approx(state.ship.heading_deg, abs=1e-9)
    np.testing.assert_allclose(ship.source_band_db, state.ship.source_band_db, atol=1e-9)
    np.testing.assert_allclose(whales.xy_m, state.whales.xy_m, atol=1e-6)
    np.testing.assert_allclose(whales.cumulative_sel_db, state.whales.cumulative_sel_db, atol=1e-9)
    np.testing.assert_allclose(whales.received_band_db, state.whales.received_band_db, atol=1e-9)


def test_baseline_playback_and_bad_choice() -> None:
    plan = case.plan()
    pb = Playback.from_plan(plan, which="baseline")
    ship, whales = pb.at(pb.end_s)
    np.testing.assert_allclose([ship.x_m, ship.y_m], plan.baseline.xy_m[-1], atol=1e-6)
    np.testing.assert_allclose(whales.cumulative_sel_db, plan.baseline_exposure.sel_db, atol=1e-9)
    with pytest.raises(Exception, match="choose 'optimal' or 'baseline'"):
        Playback.from_plan(plan, which="fastest")  # type: ignore[arg-type]
