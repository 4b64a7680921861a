"""Operator-facing rules without a browser: levels, what-if input, plan history, audit, cancel."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from mute_console.console.audit import AuditLog
from mute_console.console.history import PlanHistory
from mute_console.console.levels import (
    BROADBAND_SCALE_DB,
    as_gaps,
    axis_range_db,
    fit_scale_db,
    fixed_scale_db,
    level_text,
)
from mute_console.console.replan import Replanner, plan_with_progress
from mute_console.console.session import ConsoleSession
from mute_console.console.what_if_input import read_what_if
from mute_console.errors import MuteError


def test_no_path_levels_are_dashes_and_gaps() -> None:
    assert level_text(-207.1) == "-" and level_text(float("nan")) == "-" and level_text(112.34) == "112.3"
    v = as_gaps([-207.1, 110.0, 95.0, -185.3])
    assert np.isnan(v[[0, 3]]).all() and v[1] == 110.0
    lo, hi = axis_range_db([-207.1, 88.0, 124.0, -185.3])
    assert 80.0 <= lo < 88.0 and 124.0 < hi <= 130.0  # only the real levels set the axis
    assert fixed_scale_db(True) == BROADBAND_SCALE_DB and fixed_scale_db(False) != fixed_scale_db(True)
    lo, hi = fit_scale_db(np.r_[np.full(50, -207.0), np.linspace(90.0, 120.0, 100)])
    assert lo >= 85.0 and hi <= 125.0


@pytest.mark.parametrize(
    ("texts", "problem"),
    [
        ({"speed_min_kn": "15", "speed_max_kn": "14"},
         "maximum speed must be more than the minimum, 15 kn; you typed 14 kn"),
        ({"speed_max_kn": "-3"}, "maximum speed cannot be negative; you typed -3 kn"),
        ({"eta_h": "abc"}, "ETA must be a number of hours; “abc” is not a number"),
        ({"eta_h": ""}, "ETA is empty"),
        ({"speed_max_kn": "1e3"}, "maximum speed must be at most 40 kn; you typed 1000 kn"),
        ({"eta_h": "0.1"}, "ETA must be at least 0.5 h; you typed 0.1 h"),
        ({"time_budget_s": "0"}, "GA budget must be at least 1 s"),
    ],
)  # fmt: skip
def test_what_if_input_is_refused_in_plain_words(texts: dict[str, str], problem: str) -> None:
    read = read_what_if(texts)
    assert not read.ok and problem in read.message
    assert "_kn" not in read.message and "eta_h" not in read.message


def test_what_if_input_is_read_exactly_as_typed() -> None:
    read = read_what_if({"eta_h": " 12,5 ", "speed_min_kn": "0.1", "speed_max_kn": "14"})
    assert read.ok and read.values == {"eta_h": 12.5, "speed_min_kn": 0.1, "speed_max_kn": 14.0}


def test_plan_history_keeps_one_reference_baseline(env, field, plan, make_scenario) -> None:
    from mute_console.planning.plan import plan_scenario

    other = plan_scenario(make_scenario(voyage__eta_h=plan.optimal.eta_h - 0.5), env, field, optimizer="dp")
    h = PlanHistory()
    h.add(plan, "startup")
    h.add(other, "Replan, tab 1")
    assert h.reference is not None and h.reference.j_s_db == pytest.approx(plan.baseline_exposure.j_s_db)
    assert [h.role(r) for r in h.records] == ["previous", "current"]
    table = h.markdown()
    assert "plan 1 (previous)" in table and "plan 2 (current)" in table
    delta = other.optimal_exposure.j_s_db - plan.baseline_exposure.j_s_db
    assert f"{delta:+.2f}" in table  # against the first baseline, not the rebuilt one
    from mute_console.planning.fuel import FuelModel

    fuel = FuelModel.for_scenario(plan.scenario)
    row = next(line for line in table.splitlines() if line.startswith("| fuel, estimate (t) |"))
    cells = [c.strip() for c in row.strip("|").split("|")][1:]
    want = [fuel.fuel_t(v) for v in (plan.baseline, plan.optimal, other.optimal)]
    assert cells == [f"{f:.1f}" for f in want] and want[2] > want[1]  # an earlier ETA burns more
    h.pin(1)
    h.add(plan, "again")  # plan 1 is current again, still pinned
    h.add(other, "again")
    assert [r.number for r in h.records] == [1, 2]
    with pytest.raises(MuteError):
        h.pin(7)


def test_audit_log_names_the_client(caplog: pytest.LogCaptureFixture) -> None:
    log = AuditLog()
    seen = []
    log.on_entry(seen.append)
    with caplog.at_level("INFO", logger="mute_console.audit"):
        log.record(3, "replan", "started", "ETA 12 h")
        log.record(None, "replan", "done", "new plan")
    assert [e.client for e in log.entries()] == ["tab 3", "server"] and len(seen) == 2
    assert "tab 3: replan started (ETA 12 h)" in caplog.text


def test_cancel_is_immediate_and_the_late_result_is_dropped(env, field, plan, make_scenario) -> None:
    """Cancel during a long stage: status cancelled at once, the old plan stays, a new replan may start."""
    session = ConsoleSession(env=env, field=field)
    session.open_scenario(plan.scenario, plan=False)
    session.state.set_plan(plan)
    release, inside = threading.Event(), threading.Event()

    def slow_plan(*args, **kwargs):  # the real planner, held inside its speed-table stage
        def progress(fraction: float, message: str) -> None:
            kwargs["progress"](fraction, message)
            if "speed tables" in message:
                inside.set()
                release.wait(60.0)

        return plan_with_progress(*args, progress=progress, cancelled=kwargs["cancelled"])

    replanner = Replanner(session.state, env, field, plan_fn=slow_plan)
    session.replanner = replanner
    assert session.replan(reason="Replan", client=1)
    assert inside.wait(60.0)
    assert not session.replan(reason="Replan", client=2)  # refused, saying who started it
    assert "Replan, tab 1" in session.audit.entries()[-1].detail
    assert session.cancel_replan(client=1)
    assert session.state.replan.state == "cancelled" and not replanner.busy
    assert replanner._thread is not None and replanner._thread.is_alive()
    assert session.replan(reason="Replan", client=2)  # waits for the cancelled one in its own thread
    assert session.cancel_replan(client=2)
    release.set()
    assert replanner.wait(60.0)
    time.sleep(0.2)
    assert session.state.plan is plan and session.state.replan.state == "cancelled"
