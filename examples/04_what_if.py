"""04 - What-if without a browser: change the ETA and the speed bounds, replan, compare.

The operator's constraints live in the shared twin state (exactly what the
What-if panel and the ROS 2 planner parameter set); a replan plans the
scenario with them in a background thread, reporting progress. An
infeasible request is refused with the reason and keeps the previous plan.

    .venv/bin/python examples/04_what_if.py
"""

from __future__ import annotations

from mute_console.acoustics.tl_field import field_by_name
from mute_console.console.session import ConsoleSession
from mute_console.scenario import load_scenario, parse_scenario


def main() -> None:
    doc = load_scenario("scenarios/C1M1-fixed-route.yaml").model_dump(mode="json")
    doc["voyage"]["n_legs"] = 20
    doc["optimizer"]["speed_optimizer"] = "dp"
    scenario = parse_scenario(doc, source="small C1M1 fixed route")

    session = ConsoleSession(field=field_by_name("analytic", 6.0))
    session.state.subscribe(
        "replan", lambda _t, st: print(f"  [{st.state} {st.progress * 100:3.0f} %] {st.message}")
    )
    session.state.subscribe("notice", lambda _t, n: print(f"  notice ({n.level}): {n.message}"))
    session.open_scenario(scenario)
    session.replanner.wait()
    first = session.state.plan

    print("what if we may arrive 30 min earlier, at up to 17 kn?")
    session.set_constraints(eta_h=scenario.voyage.eta_h - 0.5, speed_max_kn=17.0)
    session.replan()
    session.replanner.wait()
    second = session.state.plan
    print(f"J_s {first.optimal_exposure.j_s_db:.2f} -> {second.optimal_exposure.j_s_db:.2f} dB re 1 uPa^2 h")

    print("and in 5 h?")
    session.set_constraints(eta_h=5.0)
    session.replan()  # refused: 156.91 NM in 5 h needs 31 kn
    assert session.state.plan is second
    session.close()


if __name__ == "__main__":
    main()
