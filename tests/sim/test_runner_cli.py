"""``mute simulate`` end to end: SEL against ``mute plan``'s plan.json, and bad input exits 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import sim_twin_case as case
import yaml

from mute_console.cli.main import main
from mute_console.io.plan_file import write_plan


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The case's scenario YAML and the plan.json ``mute plan --out`` writes for it."""
    folder = tmp_path_factory.mktemp("twin")
    scenario = folder / "T30.yaml"
    scenario.write_text(yaml.safe_dump(case.scenario_doc()))
    write_plan(case.plan(), folder)
    return scenario, folder / "plan.json"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_reproduces_the_plan_json_sel(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario, plan = files
    steps = tmp_path / "steps.csv"
    code, out, err = _run(
        capsys, "simulate", "--scenario", str(scenario), "--plan", str(plan), "--tl", "analytic",
        "--log", str(steps), "--json",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out)
    saved = json.loads(plan.read_text())
    assert doc["steps"] == 200 and doc["simulated_h"] == pytest.approx(case.scenario().voyage.eta_h)
    assert set(doc["per_whale_sel_db"]) == {"W1", "W2"}
    for wid, row in doc["per_whale_sel_db"].items():
        assert row["plan_sel_db"] == saved["per_whale_sel_db"][wid]["optimal"]
        assert abs(row["sel_db"] - row["plan_sel_db"]) < 0.1
    assert doc["max_abs_delta_db"] < 0.1
    assert doc["j_s_db"] == pytest.approx(saved["optimal"]["j_s_db"], abs=0.1)
    assert doc["propagation"] == "analytic" and doc["replans"] == 0 and doc["warnings"] == []
    with steps.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 200 * 2 and rows[-1]["whale"] == "W2"
    assert float(rows[-1]["cumulative_sel_db"]) == pytest.approx(
        doc["per_whale_sel_db"]["W2"]["sel_db"], abs=1e-4
    )


def test_simulate_plans_first_without_a_plan(
    files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    scenario, _ = files
    code, out, err = _run(
        capsys, "simulate", "--scenario", str(scenario), "--optimizer", "dp", "--tl", "analytic",
        "--no-progress", "--json",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out)
    assert doc["plan"] == "planned now (dp)" and doc["max_abs_delta_db"] < 0.1


def test_simulate_text_output(files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    scenario, plan = files
    code, out, err = _run(
        capsys, "simulate", "--scenario", str(scenario), "--plan", str(plan), "--tl", "analytic"
    )
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("T30: 200 steps, 2.73 h simulated")
    assert lines[1].startswith("  W1: SEL ") and "(plan " in lines[1]
    assert lines[3].startswith("  J_s ") and "replans 0" in lines[3]


def _one_line_error(code: int, err: str, needle: str) -> None:
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], err
    assert "Traceback" not in err


def test_missing_and_corrupt_plan_files_exit_2(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario, plan = files
    base = ["simulate", "--scenario", str(scenario), "--tl", "analytic", "--json"]
    _one_line_error(*_run(capsys, *base, "--plan", str(tmp_path / "nope.json"))[::2], "plan file not found")
    cut = tmp_path / "cut.json"
    cut.write_text(plan.read_text()[:2000])
    _one_line_error(*_run(capsys, *base, "--plan", str(cut))[::2], "not a valid plan.json")
    doc = json.loads(plan.read_text())
    del doc["legs"][3]["speed_kn"]
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(doc))
    _one_line_error(*_run(capsys, *base, "--plan", str(broken))[::2], "legs[3] is missing speed_kn")
    doc = json.loads(plan.read_text())
    doc["legs"] = doc["legs"][:10]
    short = tmp_path / "short.json"
    short.write_text(json.dumps(doc))
    _one_line_error(*_run(capsys, *base, "--plan", str(short))[::2], "ETA")
    doc = json.loads(plan.read_text())
    doc["scenario"] = "C1M2"
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    _one_line_error(*_run(capsys, *base, "--plan", str(other))[::2], "is a plan for scenario 'C1M2'")


def test_bad_scenario_and_options_exit_2(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario, plan = files
    doc = case.scenario_doc()
    doc["voyage"]["eta_h"] = 1.0  # 30 NM in 1 h needs 30 kn, above the 16 kn maximum
    late = tmp_path / "fast.yaml"
    late.write_text(yaml.safe_dump(doc))
    code, _, err = _run(capsys, "simulate", "--scenario", str(late), "--tl", "analytic")
    _one_line_error(code, err, "infeasible ETA")
    base = ["simulate", "--scenario", str(scenario), "--plan", str(plan), "--tl", "analytic"]
    _one_line_error(*_run(capsys, *base, "--real-time-factor", "0")[::2], "--real-time-factor")
    _one_line_error(*_run(capsys, *base, "--record", str(tmp_path / "no" / "x.mcap"))[::2], "does not exist")
    _one_line_error(*_run(capsys, *base, "--step-s", "-1")[::2], "--step-s")
    code, _, err = _run(capsys, "simulate", "--scenario", str(tmp_path / "missing.yaml"))
    _one_line_error(code, err, "scenario file not found")


def test_simulate_records_what_it_logs(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mute_console.io.mcap_reader import load_recording

    scenario, plan = files
    out_file = tmp_path / "run.mcap"
    code, out, err = _run(
        capsys, "simulate", "--scenario", str(scenario), "--plan", str(plan), "--tl", "analytic",
        "--record", str(out_file), "--json",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out)
    assert doc["recording"] == str(out_file) and out_file.is_file()
    rec = load_recording(out_file)
    assert rec.times_s.size == doc["steps"] == 200
    logged = [doc["per_whale_sel_db"][w]["sel_db"] for w in ("W1", "W2")]
    assert rec.final_sel_db == pytest.approx(logged, abs=1e-6)
