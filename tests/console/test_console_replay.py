"""Headless replay: a real twin recording shown by the console's session."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mute_console.acoustics import metrics
from mute_console.console.replay_source import RecordedVoyage
from mute_console.console.session import ConsoleSession
from mute_console.errors import MuteError
from mute_console.io.mcap_reader import load_recording
from mute_console.planning.plan import Plan


@pytest.fixture()
def replay(env, field, recording: Path) -> ConsoleSession:
    s = ConsoleSession(env=env, field=field)
    s.open_recording(recording)
    yield s
    s.close()


def test_scrubbing_a_recording_shows_the_recorded_ship(replay: ConsoleSession, recording: Path) -> None:
    rec = load_recording(recording)
    assert replay.mode == "replay" and replay.state.scenario.name == "C1M2-small"
    for i in (0, 17, rec.ship_times_s.size // 2, rec.ship_times_s.size - 1):
        ship, _ = replay.scrub(float(rec.ship_times_s[i]))
        assert (ship.lat, ship.lon) == pytest.approx((rec.ship_lat[i], rec.ship_lon[i]), abs=1e-9)
        assert ship.speed_kn == pytest.approx(rec.ship_speed_kn[i])
        assert ship.heading_deg == pytest.approx(rec.ship_heading_deg[i], abs=1e-6)
        assert replay.state.ship is ship


def test_scrubbing_a_recording_shows_the_logged_levels(replay: ConsoleSession, recording: Path) -> None:
    rec = load_recording(recording)
    j = rec.times_s.size // 3
    _, whales = replay.scrub(float(rec.times_s[j]))
    assert whales.ids == rec.whale_ids
    assert whales.received_db == pytest.approx(rec.received_db[:, j])
    assert whales.cumulative_sel_db == pytest.approx(rec.cumulative_sel_db[:, j])
    assert whales.xy_m == pytest.approx(rec.whale_xy_m[:, j])


def test_recording_results_and_routes(replay: ConsoleSession, recording: Path, plan: Plan) -> None:
    rec = load_recording(recording)
    r = replay.results()
    assert r is not None and r.followed == "recorded"
    assert r.j_s.optimal_db == pytest.approx(float(metrics.mean_sel_db(rec.final_sel_db)))
    # the twin's logged SEL reproduces the plan it sailed, and the table's reference is that plan's baseline
    assert r.j_s.optimal_db == pytest.approx(plan.optimal_exposure.j_s_db, abs=0.01)
    assert r.j_s.baseline_db == pytest.approx(plan.baseline_exposure.j_s_db, abs=1e-6)
    lines = {line.name: line for line in replay.route_lines()}
    assert "recorded" in lines
    assert lines["recorded"].xy_m[-1] == pytest.approx(rec.ship_xy_m[np.argmax(rec.ship_times_s)])


def test_replay_refuses_to_replan(replay: ConsoleSession) -> None:
    notices = []
    replay.state.subscribe("notice", lambda _t, n: notices.append(n))
    assert not replay.replan()
    assert notices[-1].level == "warning"


def test_truncated_recording_is_shown_with_a_warning(tmp_path, env, field, recording: Path) -> None:
    cut = tmp_path / "cut.mcap"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    s = ConsoleSession(env=env, field=field)
    notices = []
    s.state.subscribe("notice", lambda _t, n: notices.append(n))
    try:
        voyage = s.open_recording(cut)
        assert voyage.recording.truncated
        assert notices and notices[-1].level == "warning" and "truncated" in notices[-1].message
        assert s.scrub(voyage.t_end_s) is not None
    finally:
        s.close()


def test_missing_recording_is_a_mute_error(tmp_path) -> None:
    with pytest.raises(MuteError):
        RecordedVoyage.from_file(tmp_path / "nope.mcap")
