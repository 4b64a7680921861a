"""The shipped recordings of the paper's four cases replay headlessly to their logged and planned SEL."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mute_console.io.mcap_reader import load_recording
from mute_console.paths import SCENARIOS_DIR
from mute_console.sim.replay import replay_exposure

RECORDINGS = SCENARIOS_DIR / "recordings"
CASES = ("C1M1", "C1M2", "C2M1", "C2M2")
VOYAGES = ("baseline", "optimal")
FILES = [RECORDINGS / f"{c}-{v}.mcap" for c in CASES for v in VOYAGES]


def test_the_four_cases_are_shipped_small_with_an_index() -> None:
    assert sorted(p.name for p in RECORDINGS.glob("*.mcap")) == sorted(p.name for p in FILES)
    index = {e["file"]: e for e in json.loads((RECORDINGS / "index.json").read_text())["recordings"]}
    assert set(index) == {p.name for p in FILES}
    for path in FILES:
        assert path.stat().st_size < 1_000_000, path.name
        assert index[path.name]["size_bytes"] == path.stat().st_size
        assert index[path.name]["max_abs_delta_vs_plan_db"] < 0.1


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_shipped_recording_replays_to_the_logged_and_planned_sel(path: Path) -> None:
    rec = load_recording(path)
    assert rec.complete and not rec.truncated
    case, voyage = path.stem.split("-")
    assert rec.metadata["mute"]["scenario"] == case and rec.metadata["mute"]["voyage"] == voyage
    assert rec.n_whales == (1 if case.endswith("M1") else 5)
    result = replay_exposure(rec)
    assert result.ok, result.mismatches
    doc = result.summary()
    planned = doc["planned"]
    assert planned["voyage"] == voyage
    for w in doc["whales"]:
        assert abs(w["sel_recomputed_db"] - w["sel_logged_db"]) < 0.1
        assert abs(w["sel_logged_db"] - planned["per_whale_sel_db"][w["id"]]) < 0.1
    assert abs(doc["j_s_db"]["recomputed"] - planned["j_s_db"]) < 0.1
    index = {e["file"]: e for e in json.loads((RECORDINGS / "index.json").read_text())["recordings"]}
    assert doc["j_s_db"]["logged"] == pytest.approx(index[path.name]["j_s_db"], abs=1e-9)
    assert doc["propagation_used"] == index[path.name]["propagation"]
