"""``mute plan`` end to end on the fixed-route case: constraints hold and the reduction is real."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mute_console.cli.main import main
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.plan import plan_scenario
from mute_console.scenario import load_scenario


def test_fixed_route_dp_plan_meets_constraints() -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1-fixed-route.yaml")
    plan = plan_scenario(scenario, optimizer="dp")
    assert plan.route.planner == "fixed"
    opt, base = plan.optimal, plan.baseline
    assert opt.eta_h == pytest.approx(scenario.voyage.eta_h)
    assert abs(plan.speed.distance_error_m) <= scenario.voyage.distance_tolerance_m
    assert abs(opt.tdt_nm - plan.route.length_nm) * 1852 <= scenario.voyage.distance_tolerance_m
    assert np.all(opt.speeds_kn >= scenario.ship.speed_min_kn - 1e-9)
    assert np.all(opt.speeds_kn <= scenario.ship.speed_max_kn + 1e-9)
    # Same whales, same models: the optimiser's own J_s (power tables on a 50 m along-route grid)
    # and the recomputed one (exact positions) agree. With the Bellhop table's sharp island-shadow
    # edges the DP finds the grid's interpolation error there: 0.64 dB on this case (the GA 0.03 dB
    # on C1M1), hence 1 dB here; the reduction itself is 10 dB.
    assert plan.speed.j_s_db == pytest.approx(plan.optimal_exposure.j_s_db, abs=1.0)
    assert plan.optimal_exposure.j_s_db < plan.baseline_exposure.j_s_db - 5.0
    assert plan.delta_j_s_db == pytest.approx(plan.optimal_exposure.j_s_db - plan.baseline_exposure.j_s_db)
    np.testing.assert_allclose(opt.xy_m[0], base.xy_m[0], atol=1.0)


def test_plan_cli_writes_plan_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = str(SCENARIOS_DIR / "C1M1-fixed-route.yaml")
    assert (
        main(
            [
                "plan",
                "--scenario",
                scenario,
                "--optimizer",
                "dp",
                "--out",
                str(tmp_path),
                "--json",
                "--no-progress",
            ]
        )
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    for key in ("baseline", "optimal", "delta_j_s_db", "per_whale_sel_db", "route_nm", "timings_s"):
        assert key in doc
    assert set(doc["baseline"]) >= {"eta_h", "tdt_nm", "j_s_db"}
    saved = json.loads((tmp_path / "plan.json").read_text())
    assert len(saved["legs"]) == 100
    assert (tmp_path / "plan.csv").read_text().count("\n") == 101
    assert Path(doc["figure"]).is_file()


def test_report_table_row(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", "--cases", "C1M1-fixed-route", "--optimizer", "dp", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["case"] == "C1M1-fixed-route"
    assert row["paper"]["delta_j_s_db"] == -6.47
    assert row["delta_j_s_db"] == pytest.approx(row["optimal"]["j_s_db"] - row["baseline"]["j_s_db"])
    assert main(["report", "--cases", "C9"]) == 2


def test_cancel_while_the_speed_tables_build_stops_at_the_next_chunk() -> None:
    """The table build reports its progress by chunk and stops at the first chunk after a cancel."""
    from mute_console.acoustics.tl_field import AnalyticField
    from mute_console.planning.plan import PlanCancelled

    scenario = load_scenario(SCENARIOS_DIR / "C1M1-fixed-route.yaml")
    field = AnalyticField(source_depth_m=scenario.environment.source_depth_m)
    seen: list[str] = []

    def progress(_f: float, message: str) -> None:
        seen.append(message)

    def cancelled() -> bool:  # true from the first chunk of the tables on
        return any(m.startswith("building the speed tables:") for m in seen)

    with pytest.raises(PlanCancelled):
        plan_scenario(scenario, field=field, optimizer="dp", on_progress=progress, cancelled=cancelled)
    chunks = [m for m in seen if m.startswith("building the speed tables:")]
    assert chunks == ["building the speed tables: 0 %"]
    assert not any(m.startswith(("optimising", "DP pass")) for m in seen)
