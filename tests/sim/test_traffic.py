"""Other vessels on AIS: their class, dead reckoning, source levels and the "traffic" term at the whales."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sim_twin_case as case

from mute_console.acoustics.bands import STANDARD_BANDS, power_sum_db
from mute_console.acoustics.source_levels import Ship, get_model
from mute_console.data.geo import KNOT_M_S, latlon_to_utm, utm_to_latlon
from mute_console.sim.runner import Simulation
from mute_console.sim.state import TrafficState, TwinState, VesselReport
from mute_console.sim.traffic import DEFAULT_LENGTH_M, STALE_S, TrafficAgent, TrafficMeter, vessel_class


@pytest.mark.parametrize(
    ("ais_type", "length", "sog", "je"),
    [(80, 200.0, 12.0, "tanker"), (70, 200.0, 12.0, "bulker"), (70, 300.0, 20.0, "container"),
     (60, 250.0, 18.0, "cruise"), (60, 40.0, 18.0, "passenger"), (52, 30.0, 8.0, "tug"),
     (None, None, 10.0, "other")],
)  # fmt: skip
def test_vessel_class_follows_the_ais_type_table(ais_type, length, sog, je) -> None:
    cls, metres, notes = vessel_class(ais_type, length, sog)
    assert cls == je
    assert metres == (length if length is not None else DEFAULT_LENGTH_M)
    assert bool(notes) == (ais_type is None)


def test_agent_dead_reckons_merges_static_data_and_drops_stale_vessels() -> None:
    agent = TrafficAgent(STANDARD_BANDS)
    agent.apply(VesselReport(7, 5, name="TANKER", ais_type=80, length_m=183.0), now_s=0.0)
    assert agent.vessels(0.0) == () and not agent.seen  # static data alone: no position yet
    agent.apply(VesselReport(7, 1, lat=48.6, lon=-123.2, sog_kn=10.0, cog_deg=90.0), now_s=100.0)
    (v,) = agent.vessels(160.0)
    assert (v.name, v.je_class, v.length_m, v.last_report_s) == ("TANKER", "tanker", 183.0, 100.0)
    x0, y0 = latlon_to_utm(48.6, -123.2)
    assert math.hypot(v.x_m - x0, v.y_m - y0) == pytest.approx(10.0 * KNOT_M_S * 60.0, rel=1e-3)
    assert v.x_m > x0  # east
    ship = Ship(ship_class="tanker", speed_kn=10.0, length_m=183.0)
    expect = float(power_sum_db(get_model("jomopans-echo").band_levels_db(ship, STANDARD_BANDS), axis=-1))
    assert v.source_level_db == pytest.approx(expect)
    agent.apply(VesselReport(8, 1, lat=48.5, lon=-123.1, sog_kn=0.2), now_s=150.0)  # moored
    slow = next(x for x in agent.vessels(160.0) if x.mmsi == 8)
    assert math.isnan(slow.source_level_db)
    assert [x.mmsi for x in agent.vessels(100.0 + STALE_S + 1.0)] == [8]
    assert agent.vessels(150.0 + STALE_S + 1.0) == ()
    later = 150.0 + STALE_S + 10.0  # back after a gap: its static data is still known
    agent.apply(VesselReport(7, 1, lat=48.6, lon=-123.2, sog_kn=10.0, cog_deg=90.0), now_s=later)
    (back,) = agent.vessels(later)
    assert (back.name, back.je_class, back.length_m) == ("TANKER", "tanker", 183.0)


def test_meter_sums_vessels_at_each_whale() -> None:
    field = case.field()
    agent = TrafficAgent(field.bands)
    meter = TrafficMeter(agent, field)
    agent.apply(VesselReport(1, 1, lat=48.6, lon=-123.2, sog_kn=12.0, cog_deg=0.0), now_s=0.0)
    x, y = latlon_to_utm(48.6, -123.2)
    whales = np.array([[x + 1000.0, y], [x + 5000.0, y]])
    one = meter.measure(10.0, agent.vessels(0.0), ("W1", "W2"), whales, np.array([10.0, 10.0]))
    assert one.received_db[0] > one.received_db[1] > 90.0  # nearer is louder
    lat, lon = utm_to_latlon(x, y)
    agent.apply(VesselReport(2, 1, lat=float(lat), lon=float(lon), sog_kn=12.0, cog_deg=0.0), now_s=0.0)
    two = meter.measure(10.0, agent.vessels(0.0), ("W1", "W2"), whales, np.array([10.0, 10.0]))
    np.testing.assert_allclose(two.received_db - one.received_db, 10 * np.log10(2), atol=1e-6)
    energy = 10 ** (one.received_db / 10) * 10 + 10 ** (two.received_db / 10) * 10
    np.testing.assert_allclose(meter.energy("W1"), energy[0], rtol=1e-12)
    assert meter.sel_db()["W1"] == pytest.approx(10 * np.log10(energy[0] / 3600.0))


def _vessel_near_whale_1() -> VesselReport:
    scenario = case.scenario()
    w = scenario.whales.fixed[0]
    return VesselReport(316000001, 1, lat=w.lat + 0.01, lon=w.lon, sog_kn=14.0, cog_deg=270.0)


@pytest.mark.parametrize("counted", [False, True])
def test_simulation_meters_traffic_in_or_out_of_the_objective(counted: bool) -> None:
    state = TwinState()
    sim = Simulation(state, case.scenario(), env=case.env(), field=case.field(), plan=case.plan(),
                     traffic_in_objective=counted)  # fmt: skip
    seen: list[TrafficState] = []
    state.subscribe("traffic", lambda _t, v: seen.append(v))
    state.submit_vessel_report(VesselReport(316000001, 5, name="TEST TANKER", ais_type=80, length_m=200.0))
    state.submit_vessel_report(_vessel_near_whale_1())
    summary = sim.run()
    plan_j = case.plan().optimal_exposure.j_s_db
    traffic = summary["traffic"]
    assert traffic["vessels_seen"] == 1 and traffic["in_objective"] is counted
    assert seen and seen[-1].in_objective is counted and seen[0].vessels[0].name == "TEST TANKER"
    assert traffic["per_whale_sel_db"]["W1"] > traffic["per_whale_sel_db"]["W2"]
    if counted:
        own = 10 ** (np.array(list(summary["per_whale_sel_db"].values())) / 10)
        assert summary["j_s_db"] > plan_j + 0.01
        assert np.all(own > 10 ** (np.array(list(traffic["per_whale_sel_db"].values())) / 10))
    else:
        assert summary["j_s_db"] == pytest.approx(plan_j, abs=1e-9)  # reported apart
