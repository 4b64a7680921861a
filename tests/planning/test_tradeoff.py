"""``mute tradeoff``: each point is ``mute plan --optimizer dp`` at that ETA; infeasible ETAs say so."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from mute_console.cli.main import main
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.fuel import FuelModel
from mute_console.planning.tradeoff import TradeoffPoint, eta_grid, knee_point
from mute_console.voyage import Voyage

FIXED = SCENARIOS_DIR / "C1M1-fixed-route.yaml"


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.long  # make test-long
def test_each_point_is_mute_plan_dp_at_that_eta(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fig = tmp_path / "tradeoff.png"
    doc = _json(
        capsys, "tradeoff", "--scenario", str(FIXED), "--eta-range", "9.5", "12.5", "--step-min", "90",
        "--tl", "analytic", "--out", str(fig), "--json",
    )  # fmt: skip
    points = {p["eta_h"]: p for p in doc["points"]}
    assert sorted(points) == [9.5, 11.0, 12.36, 12.5]  # the grid and the scenario's own ETA
    assert points[12.36]["scenario_eta"] and not points[11.0]["scenario_eta"]
    slow = points[9.5]  # 156.91 NM in 9.5 h needs 16.5 kn: above the 16 kn bound
    assert not slow["feasible"] and "infeasible ETA" in slow["reason"] and slow["j_s_db"] is None
    for eta in (11.0, 12.5):
        p = points[eta]
        assert p["feasible"] and p["j_s_db"] < p["baseline_j_s_db"]
        scenario = yaml.safe_load(FIXED.read_text())
        scenario["voyage"]["eta_h"] = eta
        path = tmp_path / f"eta_{eta}.yaml"
        path.write_text(yaml.safe_dump(scenario))
        plan = _json(
            capsys, "plan", "--scenario", str(path), "--optimizer", "dp", "--tl", "analytic", "--json"
        )
        assert p["j_s_db"] == pytest.approx(plan["optimal"]["j_s_db"], abs=1e-9)
        assert p["baseline_j_s_db"] == pytest.approx(plan["baseline"]["j_s_db"], abs=1e-9)
    # slower is quieter and burns less fuel; the fuel is an estimate in tonnes of a plausible size
    assert points[12.5]["j_s_db"] < points[11.0]["j_s_db"] and points[12.5]["fuel_t"] < points[11.0]["fuel_t"]
    assert 5 < points[12.36]["fuel_t"] < 60 and points[12.36]["co2_t"] == pytest.approx(
        3.114 * points[12.36]["fuel_t"]
    )
    assert doc["knee_method"].startswith("Kneedle") and fig.is_file() and fig.stat().st_size > 10_000


def test_tradeoff_input_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv, needle in (
        (["--eta-range", "12", "10"], "need 0 < H0 <= H1"),
        (["--eta-range", "1", "90", "--step-min", "1"], "more than 200"),
        (["--step-min", "0"], "--step-min"),
        (["--out", str(tmp_path / "fig.txt")], "must end in .png"),
    ):
        assert main(["tradeoff", "--scenario", str(FIXED), *argv]) == 2
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert len(err) == 1 and err[0].startswith("error: ") and needle in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_grid_knee_and_fuel_model() -> None:
    assert eta_grid(10.0, 11.0, 15) == [10.0, 10.25, 10.5, 10.75, 11.0]
    pts = [TradeoffPoint(e, True, j_s_db=j) for e, j in [(10, 120.0), (11, 112.0), (12, 110.0), (13, 109.5)]]
    flat = [TradeoffPoint(e, True, j_s_db=100 + 0.1 * (e % 2)) for e in range(10, 15)]
    assert knee_point(flat) is None  # a flat curve has no knee
    bumpy = [
        TradeoffPoint(e, True, j_s_db=j) for e, j in [(10, 120.0), (11, 110.0), (12, 114.0), (13, 104.0)]
    ]
    assert knee_point(bumpy) is None  # nor one that is not monotone
    assert knee_point(pts) is pts[1]
    assert knee_point(pts[:2]) is None
    fuel = FuelModel.for_ship("other", 208.8, 11.0)
    assert fuel.displacement_t == pytest.approx(1.025 * 0.70 * 208.8 * 208.8 / 6.5 * 11.0)
    import numpy as np

    v = Voyage(np.array([0.0, 3600.0, 7200.0]), np.zeros((3, 2)), np.array([10.0, 20.0]))
    # fuel ~ v^3 t: the 20 kn hour burns 8 times the 10 kn hour
    assert fuel.fuel_t(v) == pytest.approx(9 * fuel.power_kw(np.array([10.0]))[0] * 190e-6)


def _t30(**overrides: object):  # the 30 NM twin case: two moving whales, fixed route, analytic TL
    import sys

    sys.path.insert(0, str(Path(__file__).parents[1] / "sim"))
    import sim_twin_case as case

    from mute_console.scenario import parse_scenario

    return case, parse_scenario(case.scenario_doc(**overrides), source="T30")


def test_moving_whales_are_one_simulation_for_every_eta() -> None:
    """Every ETA's whales are the one clock simulation sampled at that ETA's times (a per-ETA
    simulation starts the whales at each ETA's first sample time, so they sit metres apart)."""
    import numpy as np

    from mute_console.planning.tradeoff import eta_tradeoff, whale_clock_s
    from mute_console.whales import whales_for_scenario

    case, sc = _t30()
    own = sc.voyage.eta_h
    t = eta_tradeoff(sc, [own - 0.25, own + 0.5], case.env(), case.field())
    assert all(p.feasible and p.baseline_feasible for p in t.points) and len(t.plans) == 3
    clock = whales_for_scenario(sc, case.env(), whale_clock_s(sc, own + 0.5, 10))
    assert clock.times_s[-1] >= (own + 0.5) * 3600 - clock.times_s[1] + clock.times_s[0]
    for eta, plan in t.plans.items():
        same = clock.at_times(plan.whales.times_s)
        assert np.abs(plan.whales.xy_m - same.xy_m).max() < 1e-6, eta
    # at the scenario's own ETA the whales (and so the point) are mute plan's
    own_plan = t.plans[round(own, 9)]
    assert np.abs(own_plan.whales.xy_m - case.plan().whales.xy_m).max() < 1e-6
    assert own_plan.optimal_exposure.j_s_db == pytest.approx(case.plan().optimal_exposure.j_s_db, abs=1e-6)
    assert "one linear simulation" in t.notes["whales"]


def test_an_infeasible_baseline_keeps_the_feasible_optimum() -> None:
    """An ETA the baseline cannot make (its port ramp from 6 kn) but the optimum can, and a baseline
    that breaks the speed-change rate: the optimum is reported, the baseline is said to be infeasible."""
    from mute_console.planning.tradeoff import eta_tradeoff

    case, sc = _t30(speed_orders={"max_change_kn_per_min": 0.1})
    length_nm = sc.baseline.tdt_nm
    fast = round(length_nm / 15.7, 3)  # 15.7 kn mean: within 8-16 kn, beyond the baseline's ramp from 6 kn
    t = eta_tradeoff(sc, [fast], case.env(), case.field())
    by_eta = {p.eta_h: p for p in t.points}
    p = by_eta[fast]
    assert p.feasible and p.j_s_db is not None and p.fuel_t is not None
    assert not p.baseline_feasible and "baseline cannot be built" in p.baseline_reason
    assert p.baseline_j_s_db is None and p.baseline_fuel_t is None and fast not in t.plans
    own = by_eta[round(sc.voyage.eta_h, 9)]
    assert own.feasible and own.baseline_j_s_db is not None  # the baseline exists but breaks the rate
    assert not own.baseline_feasible and "breaks the speed orders" in own.baseline_reason
    doc = t.to_dict()
    assert doc["points"][0]["baseline_reason"] == p.baseline_reason and "fuel_note" in doc
