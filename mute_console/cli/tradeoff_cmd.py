"""``mute tradeoff``: optimal J_s (exact DP) and a fuel / CO2 estimate against the ETA."""

from __future__ import annotations

import argparse

from mute_console.cli._args import float_in, positive
from mute_console.cli._output import add_json_flag, add_tl_flags, print_json, tl_field_from_args

DEFAULT_HALF_RANGE_H = 2.0
"""Without --eta-range: the scenario's ETA +- this (h)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "tradeoff",
        help="the ETA trade-off: optimal J_s (exact DP) and fuel/CO2 estimate per ETA, beside the baseline's",
    )
    parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument(
        "--eta-range", nargs=2, type=positive(100.0, "h"), metavar=("H0", "H1"), default=None,
        help=f"first and last ETA (h after departure); default: the scenario's +- {DEFAULT_HALF_RANGE_H:g} h",
    )  # fmt: skip
    parser.add_argument(
        "--step-min", type=float_in(1.0, 600.0, "min"), default=15.0, help="ETA step (min; default 15)"
    )
    parser.add_argument(
        "--out", default=None, help="figure file (.png, .pdf or .svg): J_s and fuel against ETA"
    )
    add_tl_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_tradeoff)


def _tradeoff(args: argparse.Namespace) -> int:
    from mute_console.outputs import FIGURE_SUFFIXES, atomic_path, check_output_file
    from mute_console.planning.tradeoff import eta_grid, eta_tradeoff
    from mute_console.scenario import load_scenario

    out = check_output_file(args.out, "--out", FIGURE_SUFFIXES) if args.out else None
    scenario = load_scenario(args.scenario)
    own = scenario.voyage.eta_h
    h0, h1 = args.eta_range or (max(0.25, own - DEFAULT_HALF_RANGE_H), own + DEFAULT_HALF_RANGE_H)
    etas = eta_grid(h0, h1, args.step_min)
    field = tl_field_from_args(args, scenario.environment.source_depth_m)
    result = eta_tradeoff(scenario, etas, field=field)
    doc = result.to_dict()
    if out is not None:
        from mute_console.plots.tradeoff import plot_tradeoff

        with atomic_path(out) as tmp:
            plot_tradeoff(result, tmp)
        doc["figure"] = str(out)
    if args.json:
        print_json(doc)
        return 0
    print(f"{scenario.name}: route {result.route_nm:.2f} NM, DP speeds, propagation {result.propagation}")
    print(f"{'ETA h':>7}{'J_s opt':>9}{'J_s base':>10}{'fuel t':>8}{'base t':>8}{'CO2 t':>8}  note")
    for p in result.points:
        mark = " <- scenario" if p.scenario_eta else ""
        mark += " <- knee" if result.knee is not None and p.eta_h == result.knee.eta_h else ""
        if not p.feasible:
            print(f"{p.eta_h:>7.2f}  infeasible: {p.reason}")
            continue
        base_j = "-" if p.baseline_j_s_db is None else f"{p.baseline_j_s_db:.2f}"
        base_f = "-" if p.baseline_fuel_t is None else f"{p.baseline_fuel_t:.1f}"
        mark += f" <- baseline infeasible: {p.baseline_reason}" if not p.baseline_feasible else ""
        print(f"{p.eta_h:>7.2f}{p.j_s_db:>9.2f}{base_j:>10}{p.fuel_t:>8.1f}{base_f:>8}{p.co2_t:>8.1f}{mark}")
    print("J_s in dB re 1 uPa^2 h; fuel and CO2 are admiralty-coefficient estimates (t)")
    print(f"fuel: {doc['fuel_note']}")
    if out is not None:
        print(f"figure: {out}")
    return 0
