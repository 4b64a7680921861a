"""``mute report``: the paper's case-study table, our numbers beside the published ones."""

from __future__ import annotations

import argparse

from mute_console.cli._output import add_json_flag, add_tl_flags, print_json, tl_field_from_args
from mute_console.paths import SCENARIOS_DIR

PAPER_CASES: tuple[str, ...] = ("C1M1", "C1M2", "C2M1", "C2M2", "C1M1-fixed-route")
PAPER_J_S_DB: dict[str, tuple[float | None, float | None, float]] = {
    "C1M1": (117.81, 110.67, -7.14),
    "C1M2": (118.55, 113.65, -4.90),
    "C2M1": (114.85, 110.34, -4.51),
    "C2M2": (116.40, 115.48, -0.92),
    "C1M1-fixed-route": (None, None, -6.47),
}
"""MUTE-DSS results (AIS -> optimal J_s and delta, dB re 1 uPa^2 h)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("report", help="plan the paper's cases and print the results table")
    parser.add_argument("--cases", nargs="+", default=list(PAPER_CASES), help="scenario names in scenarios/")
    parser.add_argument(
        "--optimizer", choices=("ga", "dp"), default=None, help="speed optimiser (default: scenario)"
    )
    add_tl_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    from mute_console.errors import MuteError
    from mute_console.io.ais import read_ais
    from mute_console.planning.plan import plan_scenario
    from mute_console.scenario import load_scenario

    field = tl_field_from_args(args)  # every paper case: source at 6 m
    rows = []
    for case in args.cases:
        path = SCENARIOS_DIR / f"{case}.yaml"
        if not path.is_file():
            raise MuteError(f"unknown case {case!r}: no {path}")
        scenario = load_scenario(path)
        summary = plan_scenario(scenario, field=field, optimizer=args.optimizer, read_ais=read_ais).summary()
        paper = PAPER_J_S_DB.get(case)
        rows.append(
            {
                "case": case,
                "baseline": summary["baseline"],
                "optimal": summary["optimal"],
                "delta_j_s_db": summary["delta_j_s_db"],
                "route_nm": summary["route_nm"],
                "propagation": summary["propagation"],
                "paper": None
                if paper is None
                else {"baseline_j_s_db": paper[0], "optimal_j_s_db": paper[1], "delta_j_s_db": paper[2]},
            }
        )
    if args.json:
        print_json(rows)
        return 0
    head = f"{'case':<18}{'ETA h':>7}{'TDT NM':>9}{'J_s base':>10}{'J_s opt':>9}{'ΔJ_s':>8}   paper ΔJ_s"
    print(head)
    print("-" * len(head))
    for r in rows:
        paper_delta = f"{r['paper']['delta_j_s_db']:+.2f}" if r["paper"] else "-"
        print(
            f"{r['case']:<18}{r['optimal']['eta_h']:>7.2f}{r['optimal']['tdt_nm']:>9.2f}"
            f"{r['baseline']['j_s_db']:>10.2f}{r['optimal']['j_s_db']:>9.2f}"
            f"{r['delta_j_s_db']:>+8.2f}   {paper_delta}"
        )
    print(f"J_s in dB re 1 uPa^2 h; propagation: {rows[0]['propagation'] if rows else '-'}")
    return 0
