"""``mute scenario``: list and validate scenario files."""

from __future__ import annotations

import argparse

from mute_console.cli._output import add_json_flag, print_json
from mute_console.scenario import ScenarioError, list_scenarios, load_scenario


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("scenario", help="list and validate scenario files")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True

    check = actions.add_parser("check", help="validate a scenario file (schema and environment)")
    check.add_argument("file", help="scenario YAML file")
    check.add_argument(
        "--schema-only", action="store_true", help="skip the checks against the real environment data"
    )
    add_json_flag(check)
    check.set_defaults(func=_check)

    listing = actions.add_parser("list", help="list the shipped scenarios")
    add_json_flag(listing)
    listing.set_defaults(func=_list)


def _check(args: argparse.Namespace) -> int:
    try:
        scenario = load_scenario(args.file)
        if not args.schema_only:
            from mute_console.io.ais import read_ais
            from mute_console.scenario_checks import check_runnable

            check_runnable(scenario, read_ais=read_ais)
    except ScenarioError as exc:
        if args.json:
            print_json({"file": args.file, "valid": False, "problems": exc.problems})
        raise
    summary = {
        "file": args.file,
        "valid": True,
        "name": scenario.name,
        "ship": scenario.ship.name,
        "eta_h": scenario.voyage.eta_h,
        "n_legs": scenario.voyage.n_legs,
        "whales": scenario.whales.n_whales,
        "baseline": scenario.baseline.kind,
    }
    if args.json:
        print_json(summary)
    else:
        print(
            f"{args.file}: valid ({scenario.name}: {scenario.ship.name}, ETA {scenario.voyage.eta_h} h, "
            f"{scenario.whales.n_whales} whale(s), {scenario.baseline.kind} baseline)"
        )
    return 0


def _list(args: argparse.Namespace) -> int:
    rows = []
    for path in list_scenarios():
        scenario = load_scenario(path)
        rows.append({"file": str(path.name), "name": scenario.name, "description": scenario.description})
    if args.json:
        print_json(rows)
    else:
        for row in rows:
            print(f"{row['file']:<24} {row['description']}")
    return 0
