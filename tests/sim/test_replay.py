"""Headless replay of twin recordings: same SEL as the run, truncated and corrupt files reported."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import recording_case
import sim_twin_case as case
from mcap.reader import make_reader

from mute_console.acoustics.tl_field import AnalyticField
from mute_console.cli.main import main
from mute_console.errors import MuteError
from mute_console.io.mcap_reader import load_recording
from mute_console.io.mcap_writer import McapRecorder
from mute_console.sim.replay import Recording, replay_exposure, sample_durations_s
from mute_console.sim.runner import Simulation
from mute_console.sim.state import TwinState


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, Simulation]:
    """A whole twin run of the test case (DP plan, analytic TL) recorded to MCAP."""
    path = tmp_path_factory.mktemp("replay") / "t30.mcap"
    state = TwinState()
    with McapRecorder(state, path, metadata={"propagation": case.field().name, "voyage": "optimal"}):
        sim = Simulation(state, case.scenario(), env=case.env(), field=case.field(), plan=case.plan())
        summary = sim.run()
    return path, summary, sim


@pytest.fixture(scope="module")
def loaded(simulated: tuple[Path, dict, Simulation]) -> Recording:
    return load_recording(simulated[0])


def test_a_recorded_twin_run_replays_to_the_same_sel(
    simulated: tuple[Path, dict, Simulation], loaded: Recording
) -> None:
    _, summary, sim = simulated
    rec = loaded
    assert rec.complete and not rec.truncated and rec.problem is None
    assert rec.whale_ids == tuple(summary["per_whale_sel_db"])
    assert rec.times_s.size == summary["steps"]
    result = replay_exposure(rec)
    assert result.ok, result.mismatches
    assert result.integration == "midpoint"
    np.testing.assert_allclose(result.dt_s, sim.logger.dt_s, rtol=1e-9)
    logged = np.array(list(summary["per_whale_sel_db"].values()))
    assert np.max(np.abs(result.sel_db - logged)) < 0.1
    assert np.max(np.abs(result.logged_sel_db - logged)) < 1e-9
    assert abs(result.j_s_db - summary["j_s_db"]) < 0.1
    # ... which is what the plan predicted (same models)
    planned = result.summary()["planned"]
    assert planned["voyage"] == "optimal"
    assert abs(planned["j_s_db"] - result.j_s_db) < 0.1
    # the route ends at the ETA and the ship track is the planned voyage
    _stamp, times, xy = rec.routes[0]
    assert times[-1] == pytest.approx(case.plan().optimal.times_s[-1], abs=1e-6)
    np.testing.assert_allclose(xy, case.plan().optimal.xy_m, atol=1e-6)
    logged_xy = np.column_stack([sim.logger.ship_array("x_m"), sim.logger.ship_array("y_m")])
    np.testing.assert_allclose(rec.ship_xy_m, logged_xy, atol=1e-3)


def test_replay_reports_a_different_propagation_as_a_mismatch(loaded: Recording) -> None:
    rec = loaded
    other = AnalyticField(source_depth_m=6.0, transition_range_m=40.0)  # stronger spreading loss
    result = replay_exposure(rec, other)
    assert not result.ok
    assert any("recomputed SEL" in line for line in result.mismatches)
    assert np.all(np.abs(result.sel_db - result.logged_sel_db) > 1.0)


def test_replay_cli_matches_and_prints_json(simulated: tuple[Path, dict, Simulation], capsys) -> None:
    assert main(["replay", str(simulated[0]), "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] and not doc["truncated"] and doc["mismatches"] == []
    assert doc["propagation_logged"] == doc["propagation_used"] == "analytic"
    assert [w["id"] for w in doc["whales"]] == ["W1", "W2"]
    assert all(abs(w["delta_db"]) < 0.1 for w in doc["whales"])


def test_a_truncated_recording_is_reported_not_crashed_on(
    simulated: tuple[Path, dict, Simulation], loaded: Recording, tmp_path: Path, capsys
) -> None:
    data = simulated[0].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(cut), "--json"]) == 0
    out = capsys.readouterr()
    import json

    doc = json.loads(out.out)
    assert doc["truncated"] is True and doc["ok"] is True
    assert 0 < doc["samples"] < simulated[1]["steps"]
    warning = out.err.strip().splitlines()
    assert len(warning) == 1 and warning[0].startswith("warning: ") and "recovered" in warning[0]
    assert "Traceback" not in out.err
    # the recovered part is the start of the run, values intact
    rec = load_recording(cut)
    n = rec.times_s.size
    np.testing.assert_array_equal(rec.cumulative_sel_db, loaded.cumulative_sel_db[:, :n])


def test_a_recording_cut_in_its_first_chunk_or_garbage_is_a_one_line_error(
    simulated: tuple[Path, dict, Simulation], tmp_path: Path, capsys
) -> None:
    head = tmp_path / "head.mcap"
    head.write_bytes(simulated[0].read_bytes()[:4000])
    assert main(["replay", str(head)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: nothing to replay") and "recovered" in err[-1]
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all\n" * 10)
    assert main(["replay", str(junk)]) == 2
    assert "not an MCAP recording" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.mcap")]) == 2
    with simulated[0].open("rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes  # type: ignore[union-attr]
    assert len(chunks) >= 2
    middle = chunks[len(chunks) // 2]
    at = middle.chunk_start_offset + middle.chunk_length // 2
    flipped = bytearray(simulated[0].read_bytes())
    flipped[at : at + 64] = b"\xff" * 64  # corrupt the data of the middle chunk
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(flipped))
    rec = load_recording(bad)
    assert rec.truncated and rec.problem and 0 < rec.times_s.size < simulated[1]["steps"]


def test_hand_driven_recording_replays_and_a_decimated_one_is_flagged(tmp_path: Path) -> None:
    path = tmp_path / "baseline.mcap"
    state = TwinState()
    with McapRecorder(state, path, metadata={"propagation": "analytic", "voyage": "baseline"},
                      every={"/whales/markers": 10, "/whales/received_band_level": 10}):  # fmt: skip
        run = recording_case.drive(state)
    result = replay_exposure(load_recording(path))
    assert result.ok, result.mismatches
    np.testing.assert_allclose(result.sel_db, run.exposure.sel_db, atol=1e-6)
    # whales decimated too: the replay falls back to the gaps between samples and says so
    path2 = tmp_path / "coarse.mcap"
    state2 = TwinState()
    every = {t: 10 for t in ("/whales/poses", "/whales/received_level", "/whales/cumulative_sel")}
    with McapRecorder(state2, path2, metadata={"propagation": "analytic"}, every=every):
        recording_case.drive(state2)
    coarse = replay_exposure(load_recording(path2))
    assert coarse.integration == "backward"


def test_sample_durations_rebuild_contiguous_midpoint_steps() -> None:
    dt = np.array([10.0, 10.0, 4.0, 4.0, 1.5])
    t = np.cumsum(dt) - dt / 2
    got, rule = sample_durations_s(t, 0.0)
    assert rule == "midpoint"
    np.testing.assert_allclose(got, dt)
    got, rule = sample_durations_s(t[::2], 0.0)
    assert rule == "backward"
    with pytest.raises(MuteError):
        load_recording(Path("/nonexistent/x.mcap"))
