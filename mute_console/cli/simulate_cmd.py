"""``mute simulate``: run a whole voyage in the headless digital twin and report the whales' SEL.

Loads the scenario and its plan (``--plan plan.json`` from ``mute plan --out``,
or plans first), then runs the simulation as fast as it can (or paced with
``--real-time-factor``), optionally recording every topic to MCAP
(``--record``) and serving it over ROS 2 (``--ros``). Prints per-whale SEL and
J_s against what the plan predicted.

``--ais-udp PORT`` listens for live AIS (NMEA 0183 over UDP, :mod:`mute_console.io.ais_udp`):
own-ship fixes (``!AIVDO``, or ``--own-mmsi``) drive the ship as ``/ship/external_fix`` does,
other vessels are metered at the whales as a "traffic" term (in J_s only with
``--traffic-in-objective``). The run is then paced at real time unless ``--real-time-factor``
says otherwise (``mute ais-send --speed 60`` pairs with ``--real-time-factor 60``).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path
from typing import Any

from mute_console.cli._args import float_in, positive
from mute_console.cli._output import (
    add_ais_flags,
    add_json_flag,
    add_tl_flags,
    print_json,
    tl_field_from_args,
)
from mute_console.outputs import check_output_file

MAX_STEPS = 100_000
"""Most simulation steps one run may take (``--step-s`` against the scenario's ETA)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "simulate",
        help="run a voyage in the headless digital twin (optionally recorded, optionally over ROS 2)",
    )
    parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument(
        "--plan", default=None, help="plan.json written by `mute plan --out` (default: plan now)"
    )
    parser.add_argument(
        "--optimizer", choices=("ga", "dp"), default=None, help="speed optimiser for planning and replans"
    )
    parser.add_argument(
        "--record", default=None, metavar="OUT.mcap", help="record every topic to this MCAP file"
    )
    parser.add_argument("--ros", action="store_true", help="serve the twin over ROS 2 while it runs")
    parser.add_argument(
        "--real-time-factor", type=positive(1e6), default=None, metavar="X",
        help="pace the run at X simulated s per wall s (default: as fast as possible)",
    )  # fmt: skip
    parser.add_argument(
        "--step-s", type=float_in(1, 3600, "s"), default=None,
        help="step (s; default: the plan's sample interval)",
    )  # fmt: skip
    parser.add_argument(
        "--replan-interval-s", type=float_in(1, 360_000, "s"), default=None,
        help="also replan every this many simulated s",
    )  # fmt: skip
    parser.add_argument("--log", default=None, metavar="STEPS.csv", help="write the step log as CSV")
    add_ais_flags(parser)
    parser.add_argument("--no-progress", action="store_true", help="no optimiser progress bar on stderr")
    add_tl_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_simulate_with_ais)


def _recorder(state: Any, path: Path, metadata: dict[str, str]) -> Any:
    from mute_console.errors import MuteError

    try:
        from mute_console.io.mcap_writer import McapRecorder
    except ImportError as exc:
        raise MuteError(f"--record is not available: {exc}") from None
    return McapRecorder(state, path, metadata=metadata)


def _bridge(state: Any) -> Any:
    from mute_console.errors import MuteError

    try:
        from mute_console.ros.bridge import RosBridge
    except ImportError as exc:
        raise MuteError(f"--ros is not available: {exc}") from None
    return RosBridge(state)


def _simulate_with_ais(args: argparse.Namespace) -> int:
    """``--ais-udp``: bind the receiver before any slow work (a busy port fails at once), run, close it."""
    from mute_console.errors import MuteError

    for flag, value in (("--own-mmsi", args.own_mmsi), ("--traffic-in-objective", args.traffic_in_objective)):
        if value and args.ais_udp is None:
            raise MuteError(f"{flag} applies to a live AIS feed: give --ais-udp PORT too")
    if args.ais_udp is None:
        return _simulate(args)
    from mute_console.io.ais_udp import AisUdpReceiver

    receiver = AisUdpReceiver(args.ais_udp, lambda _report: None, host=args.ais_host)
    try:
        return _simulate(args, receiver)
    finally:
        receiver.close()


def _simulate(args: argparse.Namespace, receiver: Any = None) -> int:
    import numpy as np

    from mute_console.data.environment import load_environment
    from mute_console.errors import MuteError
    from mute_console.io.ais import read_ais
    from mute_console.io.plan_file import load_plan, planned_sel_db
    from mute_console.io.step_log import write_step_log
    from mute_console.planning.plan import plan_scenario
    from mute_console.scenario import load_scenario
    from mute_console.scenario_checks import check_against_environment
    from mute_console.sim.clock import check_real_time_factor
    from mute_console.sim.runner import Simulation
    from mute_console.sim.state import Notice, TwinState
    from mute_console.whales.ids import by_whale_id

    check_real_time_factor(args.real_time_factor)
    record = check_output_file(args.record, "--record", create_parent=False) if args.record else None
    log_path = check_output_file(args.log, "--log", create_parent=False) if args.log else None
    if record is not None and log_path is not None and record.resolve() == log_path.resolve():
        raise MuteError("--record and --log name the same file")
    if args.plan is not None and not Path(args.plan).is_file():
        raise MuteError(f"plan file not found: {args.plan}")

    scenario = load_scenario(args.scenario)
    eta_s = scenario.voyage.eta_h * 3600
    if args.step_s is not None and eta_s / args.step_s > MAX_STEPS:
        raise MuteError(
            f"--step-s {args.step_s:g} s gives more than {MAX_STEPS} steps over the "
            f"{scenario.voyage.eta_h:g} h voyage; use at least {eta_s / MAX_STEPS:.1f} s"
        )
    env = load_environment()
    check_against_environment(scenario, env)
    field = tl_field_from_args(args, scenario.environment.source_depth_m)
    warnings: list[str] = []

    def warn(message: str) -> None:
        warnings.append(message)
        print(f"warning: {message}", file=sys.stderr)

    t0 = time.perf_counter()
    if args.plan is not None:
        plan, doc = load_plan(args.plan, scenario, env, field)
        predicted = planned_sel_db(doc) or by_whale_id(plan.optimal_exposure.sel_db)
        plan_source = str(args.plan)
        made_with = doc.get("propagation")
        if made_with is not None and made_with != field.name:
            warn(
                f"{Path(args.plan).name} was planned with propagation {made_with!r}, "
                f"simulating with {field.name!r}"
            )
        else:
            here = by_whale_id(plan.optimal_exposure.sel_db)
            off = [abs(here[k] - v) for k, v in predicted.items() if k in here]
            if len(off) != len(here) or (off and max(off) > 0.01):
                warn(
                    f"{Path(args.plan).name}'s whales or models differ from this scenario's: "
                    "SEL will not match"
                )
    else:
        plan = plan_scenario(
            scenario, env, field, args.optimizer, progress=not args.no_progress, read_ais=read_ais
        )
        predicted = by_whale_id(plan.optimal_exposure.sel_db)
        plan_source = f"planned now ({plan.speed.method})"
    plan_s = time.perf_counter() - t0

    state = TwinState()
    state.set_scenario(scenario)
    notices: list[dict[str, str]] = []

    def on_notice(_topic: str, notice: Notice) -> None:
        notices.append({"level": notice.level, "message": notice.message})
        if notice.level != "info":
            print(f"{notice.level}: {notice.message}", file=sys.stderr)

    state.subscribe("notice", on_notice)
    metadata = {
        "scenario": scenario.name,
        "propagation": field.name,
        "plan": plan_source,
        "optimizer": args.optimizer or scenario.optimizer.speed_optimizer,
    }
    recorder: Any = None
    with contextlib.ExitStack() as stack:
        if record is not None:
            recorder = stack.enter_context(_recorder(state, record, metadata))
        rtf = args.real_time_factor
        if receiver is not None and rtf is None:
            rtf = 1.0  # a live feed runs in real time
        sim = Simulation(
            state, scenario, env=env, field=field, plan=plan, step_s=args.step_s,
            real_time_factor=rtf, optimizer=args.optimizer,
            replan_interval_s=args.replan_interval_s, traffic_in_objective=args.traffic_in_objective,
        )  # fmt: skip
        feed_counts = None
        if receiver is not None:
            from mute_console.io.ais_udp import twin_feed

            receiver.on_report, feed_counts = twin_feed(state, args.own_mmsi)
            receiver.start()
            own = f"MMSI {args.own_mmsi} and !AIVDO" if args.own_mmsi else "!AIVDO sentences"
            print(f"info: listening for AIS on {receiver.url} (own ship: {own}), "
                  f"{rtf:g}x real time", file=sys.stderr, flush=True)  # fmt: skip
        if args.ros:
            bridge = _bridge(state)
            bridge.start()
            stack.callback(bridge.close)
        if recorder is not None:
            recorder.on_error = lambda _message: sim.stop()  # reported once, below
        t1 = time.perf_counter()
        try:
            summary = sim.run()
        finally:  # an interrupted run still leaves its step log, labelled partial if it did not finish
            if log_path is not None:
                write_step_log(sim.logger, log_path, complete=sim.finished)
        run_wall_s = time.perf_counter() - t1
        if recorder is not None:
            recorder.run_complete = bool(summary["finished"])
    if recorder is not None and recorder.error is not None:
        raise MuteError(
            f"--record: recording failed ({recorder.error}); the run stopped at "
            f"t = {summary['simulated_h']:.2f} h of {summary['eta_h']:.2f} h; "
            f"what was recorded is in {recorder.partial}"
        )

    sel = summary["per_whale_sel_db"]
    per_whale = {
        wid: {
            "sel_db": value,
            "plan_sel_db": predicted.get(wid),
            "delta_db": value - predicted[wid] if wid in predicted else None,
        }
        for wid, value in sel.items()
    }
    deltas = [abs(v["delta_db"]) for v in per_whale.values() if v["delta_db"] is not None]
    plan_j = float(np.mean(list(predicted.values()))) if predicted else None
    result: dict[str, Any] = {
        "scenario": scenario.name,
        "propagation": field.name,
        "plan": plan_source,
        "plan_s": plan_s,
        "steps": summary["steps"],
        "simulated_h": summary["simulated_h"],
        "eta_h": summary["eta_h"],
        "wall_s": run_wall_s,
        "compute_s": summary["compute_s"],
        "steps_per_s": summary["steps_per_s"],
        "real_time_factor": summary["real_time_factor"],
        "per_whale_sel_db": per_whale,
        "j_s_db": summary["j_s_db"],
        "plan_j_s_db": plan_j,
        "max_abs_delta_db": max(deltas) if deltas else None,
        "replans": summary["replans"],
        "failed_replans": summary["failed_replans"],
        "recording": str(record) if record is not None else None,
        "log": str(log_path) if log_path is not None else None,
        "ros": bool(args.ros),
        "external_fixes": summary["external_fixes"],
        "traffic": summary["traffic"],
        "ais": _ais_result(receiver, feed_counts, state) if receiver is not None else None,
        "notices": notices,
        "warnings": warnings,
    }
    if args.json:
        print_json(result)
        return 0
    print(
        f"{scenario.name}: {result['steps']} steps, {result['simulated_h']:.2f} h simulated in "
        f"{run_wall_s:.2f} s (propagation {field.name}, plan: {plan_source})"
    )
    for wid, v in per_whale.items():
        planned = "" if v["plan_sel_db"] is None else f"  (plan {v['plan_sel_db']:.2f}, {v['delta_db']:+.3f})"
        print(f"  {wid}: SEL {v['sel_db']:.2f} dB re 1 uPa^2 h{planned}")
    planned_j = "" if plan_j is None else f"  (plan {plan_j:.2f})"
    print(f"  J_s {result['j_s_db']:.2f} dB re 1 uPa^2 h{planned_j}; replans {result['replans']}")
    if record is not None:
        print(f"  recording: {record}")
    if result["ais"] is not None:
        a = result["ais"]
        print(f"  AIS on {a['listen']}: {a['datagrams']} datagrams, {a['own_fixes']} own-ship fixes, "
              f"{a['traffic_reports']} reports of {a['traffic_vessels']} other vessels, "
              f"{a.get('bad checksum', 0)} bad checksums")  # fmt: skip
    if result["traffic"] is not None:
        t = result["traffic"]
        j = "-" if t["j_s_db"] is None else f"{t['j_s_db']:.2f}"
        counted = "counted in J_s" if t["in_objective"] else "not in J_s"
        print(f"  traffic ({t['vessels_seen']} vessels, {counted}): mean SEL {j} dB re 1 uPa^2 h")
    return 0


def _ais_result(receiver: Any, counts: Any, state: Any) -> dict[str, Any]:
    """The ``ais`` section of the result: the receiver's and the feed's counts, where the ship ended."""
    out: dict[str, Any] = {**receiver.summary(), **(counts.summary() if counts is not None else {})}
    ship = state.ship
    out["ship_final"] = (
        None if ship is None
        else {"t_s": ship.t_s, "lat": ship.lat, "lon": ship.lon, "speed_kn": ship.speed_kn,
              "external": ship.external}
    )  # fmt: skip
    traffic = state.traffic
    out["vessels_final"] = [
        {"mmsi": v.mmsi, "name": v.name, "ais_type": v.ais_type, "je_class": v.je_class, "lat": v.lat,
         "lon": v.lon, "sog_kn": v.sog_kn, "source_level_db": v.source_level_db}
        for v in (traffic.vessels if traffic is not None else ())
    ]  # fmt: skip
    return out
