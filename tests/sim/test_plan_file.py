"""plan.json / plan.csv: the layout stays what earlier files hold, and a written plan reads back the same."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import sim_twin_case as case

from mute_console.errors import MuteError
from mute_console.io.plan_file import LEG_FIELDS, load_plan, plan_legs, write_plan

LEG_KEYS = ("leg", "t_start_s", "t_end_s", "lat_start", "lon_start", "lat_end", "lon_end", "speed_kn")
"""Each leg of a plan.json as ``mute plan`` has always written it, in this order."""


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("plan")
    assert write_plan(case.plan(), folder) == (folder / "plan.json", folder / "plan.csv")
    return folder


def test_the_leg_layout_is_unchanged(written: Path) -> None:
    assert ("leg", *LEG_FIELDS) == LEG_KEYS
    doc = json.loads((written / "plan.json").read_text())
    assert doc["scenario"] == case.scenario().name
    assert [tuple(leg) for leg in doc["legs"]] == [LEG_KEYS] * case.scenario().voyage.n_legs
    with (written / "plan.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == LEG_KEYS
    for row, leg in zip(rows[1:], doc["legs"], strict=True):
        assert [float(v) for v in row] == pytest.approx([float(leg[k]) for k in LEG_KEYS], rel=1e-12)


def test_a_written_plan_reads_back(written: Path) -> None:
    plan = case.plan()
    back, doc = load_plan(written / "plan.json", case.scenario(), case.env(), case.field())
    np.testing.assert_allclose(back.optimal.times_s, plan.optimal.times_s, atol=1e-9)
    np.testing.assert_allclose(back.optimal.xy_m, plan.optimal.xy_m, atol=1e-3)
    np.testing.assert_allclose(back.optimal.speeds_kn, plan.optimal.speeds_kn, rtol=1e-12)
    np.testing.assert_allclose(back.optimal_exposure.sel_db, plan.optimal_exposure.sel_db, atol=1e-6)
    assert back.speed.method == plan.speed.method and back.route.planner == plan.route.planner
    assert back.speed.info == {"source": str(written / "plan.json")}
    for again, leg in zip(plan_legs(back.optimal), doc["legs"], strict=True):
        assert again == pytest.approx(leg, rel=1e-9, abs=1e-9)


def test_an_older_plan_without_optional_summary_fields_loads(written: Path, tmp_path: Path) -> None:
    """Only ``scenario`` and ``legs`` are required; the summary fields fall back to the voyage's."""
    doc = json.loads((written / "plan.json").read_text())
    slim = tmp_path / "plan.json"
    slim.write_text(json.dumps({"scenario": doc["scenario"], "legs": doc["legs"], "optimiser_j_s_db": None}))
    back, _ = load_plan(slim, case.scenario(), case.env(), case.field())
    assert back.speed.method == "unknown" and back.route.planner == "unknown"
    assert back.speed.j_s_db == back.optimal_exposure.j_s_db
    assert back.speed.route_length_m == pytest.approx(
        float(np.sum(np.hypot(*np.diff(back.optimal.xy_m, axis=0).T)))
    )


def test_a_plan_for_another_scenario_is_refused(written: Path, tmp_path: Path) -> None:
    doc = json.loads((written / "plan.json").read_text())
    other = tmp_path / "plan.json"
    other.write_text(json.dumps({**doc, "scenario": "C1M2"}))
    with pytest.raises(MuteError, match=r"plan\.json is a plan for scenario 'C1M2', not"):
        load_plan(other, case.scenario(), case.env(), case.field())
