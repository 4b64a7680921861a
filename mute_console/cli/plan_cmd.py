"""``mute plan``: the optimised voyage of a scenario against its baseline (route + speeds)."""

from __future__ import annotations

import argparse
import sys

from mute_console.cli._output import add_json_flag, add_tl_flags, print_json, tl_field_from_args
from mute_console.errors import MuteError
from mute_console.io.exports import write_exports
from mute_console.outputs import atomic_path, check_output_dir
from mute_console.planning.schedule import schedule_for_plan


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    parser = sub.add_parser(
        "plan",
        help="plan the quietest voyage of a scenario (BIT* route + GA/DP speeds) and compare with baseline",
    )
    parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument(
        "--optimizer", choices=("ga", "dp"), default=None, help="speed optimiser (default: scenario)"
    )
    parser.add_argument("--out", default=None, help="folder for plan.json, plan.csv and plan.png")
    parser.add_argument("--no-progress", action="store_true", help="no optimiser progress bar on stderr")
    parser.add_argument(
        "--schedule", choices=("csv", "json"), default=None,
        help="print the per-waypoint schedule (position, leg NM, course, speed kn, ETA UTC, exposure share)",
    )  # fmt: skip
    parser.add_argument(
        "--export", type=_formats, default=None, metavar="rtz,gpx",
        help="with --out: also write DIR/plan.rtz (IEC 61174 RTZ 1.1, for ECDIS) and/or DIR/plan.gpx",
    )  # fmt: skip
    add_tl_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_plan)


def _plan(args: argparse.Namespace) -> int:
    from mute_console.io.ais import read_ais
    from mute_console.io.plan_file import write_plan
    from mute_console.planning.plan import plan_scenario
    from mute_console.plots.voyage import plot_voyages
    from mute_console.scenario import load_scenario

    if args.export and not args.out:
        raise MuteError("--export needs --out DIR (the folder for plan.rtz / plan.gpx)")
    out = check_output_dir(args.out) if args.out else None
    scenario = load_scenario(args.scenario)

    field = tl_field_from_args(args, scenario.environment.source_depth_m)
    plan = plan_scenario(
        scenario, field=field, optimizer=args.optimizer, progress=not args.no_progress, read_ais=read_ais
    )
    summary = plan.summary()
    schedule = schedule_for_plan(plan)
    if out is not None:
        write_plan(plan, out, schedule)
        if args.export:
            summary["exports"] = write_exports(plan, schedule, out, args.export)
        from mute_console.data.environment import load_environment

        figure = out / "plan.png"
        with atomic_path(figure) as tmp:
            plot_voyages(
                load_environment(),
                [plan.baseline, plan.optimal],
                [plan.baseline_exposure, plan.optimal_exposure],
                plan.whales.xy_m,
                tmp,
                title=f"{scenario.name}: ΔJ_s {plan.delta_j_s_db:+.2f} dB (propagation: {plan.field_name})",
            )  # fmt: skip
        summary["figure"] = str(figure)
    if args.json:
        if args.schedule:
            summary["schedule"] = schedule.to_dict()
        print_json(summary)
        return 0
    if args.schedule:
        sys.stdout.write(schedule.to_csv() if args.schedule == "csv" else schedule.to_json())
        return 0
    b, o = summary["baseline"], summary["optimal"]
    route = f"route {plan.route.planner} {plan.route.length_nm:.2f} NM"
    print(f"{scenario.name}: propagation {plan.field_name}, {route}, speeds {plan.speed.method}")
    print(
        f"  baseline: ETA {b['eta_h']:.2f} h, TDT {b['tdt_nm']:.2f} NM, J_s {b['j_s_db']:.2f} dB re 1 uPa^2 h"
    )
    print(
        f"  optimal:  ETA {o['eta_h']:.2f} h, TDT {o['tdt_nm']:.2f} NM, J_s {o['j_s_db']:.2f} dB re 1 uPa^2 h"
    )
    print(f"  delta J_s {plan.delta_j_s_db:+.2f} dB")
    return 0


def _formats(text: str) -> tuple[str, ...]:
    from mute_console.io.exports import parse_formats

    try:
        return parse_formats(text)
    except MuteError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--export: ")) from None
