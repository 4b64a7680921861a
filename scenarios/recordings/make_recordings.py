"""Regenerate the shipped twin recordings: the four paper cases, baseline and optimised voyages.

Each case is planned (``plan_scenario``, DP speeds by default: deterministic,
unlike the time-budgeted GA), then both voyages are sailed by the headless
twin (:class:`~mute_console.sim.runner.Simulation`, one step per exposure
sample, ten per leg) with every topic recorded by
:class:`~mute_console.io.mcap_writer.McapRecorder`. To keep the files small the
bulky visual topics (whale markers, per-band received levels) are kept once
per leg; everything the SEL depends on is kept at every step, so
``mute replay`` recomputes the logged SEL exactly.

Usage (from the project root)::

    .venv/bin/python scenarios/recordings/make_recordings.py --tl analytic
    .venv/bin/python scenarios/recordings/make_recordings.py --tl bellhop        # once the table exists
    .venv/bin/python scenarios/recordings/make_recordings.py --cases C1M1 --optimizer ga

Writes ``<case>-baseline.mcap``, ``<case>-optimal.mcap`` and ``index.json``
(what each file holds, its J_s and the plan's prediction) next to this script.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
CASES = ("C1M1", "C1M2", "C2M1", "C2M2")
VOYAGES = ("baseline", "optimal")
PER_LEG = 10
"""Simulation steps per leg (the plan's exposure samples)."""
DECIMATION = {"/whales/markers": PER_LEG, "/whales/received_band_level": PER_LEG}
"""Visual / bulky topics kept once per leg."""


def record_case(
    case: str, tl: str, tl_table: str | None, optimizer: str, out_dir: Path, route_budget_s: float
) -> list[dict[str, Any]]:
    """Plan ``case`` and record its baseline and optimised voyages; one index entry per file."""
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.data.environment import load_environment
    from mute_console.io.mcap_writer import McapRecorder
    from mute_console.paths import SCENARIOS_DIR
    from mute_console.planning.plan import plan_scenario
    from mute_console.scenario import load_scenario
    from mute_console.sim.runner import Simulation
    from mute_console.sim.state import TwinState

    scenario = load_scenario(SCENARIOS_DIR / f"{case}.yaml")
    # BIT* runs a fixed number of batches per section; the budget only caps the wall time (a busy machine).
    budget = max(route_budget_s, scenario.optimizer.route_time_budget_s)
    scenario = scenario.model_copy(
        update={"optimizer": scenario.optimizer.model_copy(update={"route_time_budget_s": budget})}
    )
    env = load_environment()
    field = field_by_name(tl, scenario.environment.source_depth_m, tl_table)
    t0 = time.perf_counter()
    plan = plan_scenario(scenario, env, field, optimizer)  # type: ignore[arg-type]
    plan_s = time.perf_counter() - t0
    entries = []
    for which in VOYAGES:
        sailed = plan if which == "optimal" else replace(
            plan, optimal=plan.baseline, optimal_exposure=plan.baseline_exposure
        )  # fmt: skip
        predicted = sailed.optimal_exposure.sel_db
        path = out_dir / f"{case}-{which}.mcap"
        state = TwinState()
        metadata = {
            "scenario": scenario.name,
            "voyage": which,
            "voyage_label": sailed.optimal.label,
            "propagation": field.name,
            "optimizer": plan.speed.method,
            "generator": "scenarios/recordings/make_recordings.py",
        }
        t1 = time.perf_counter()
        with McapRecorder(state, path, metadata=metadata, every=DECIMATION):
            sim = Simulation(state, scenario, env=env, field=field, plan=sailed)
            summary = sim.run()
        sel = summary["per_whale_sel_db"]
        deltas = [abs(sel[f"W{i + 1}"] - float(p)) for i, p in enumerate(predicted)]
        entry = {
            "file": path.name,
            "scenario": scenario.name,
            "voyage": which,
            "propagation": field.name,
            "optimizer": plan.speed.method,
            "steps": summary["steps"],
            "eta_h": summary["eta_h"],
            "j_s_db": summary["j_s_db"],
            "per_whale_sel_db": sel,
            "planned_j_s_db": float(sailed.optimal_exposure.j_s_db),
            "max_abs_delta_vs_plan_db": max(deltas),
            "size_bytes": path.stat().st_size,
        }
        entries.append(entry)
        print(
            f"{path.name}: {entry['steps']} steps, J_s {entry['j_s_db']:.2f} dB re 1 uPa^2 h "
            f"(plan {entry['planned_j_s_db']:.2f}, max |delta| {entry['max_abs_delta_vs_plan_db']:.4f} dB), "
            f"{entry['size_bytes'] / 1024:.0f} KiB, plan {plan_s:.1f} s, "
            f"run {time.perf_counter() - t1:.1f} s",
            file=sys.stderr,
        )
    return entries


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tl", choices=("auto", "bellhop", "analytic"), required=True,
                        help="propagation to plan and simulate with (named in every recording)")  # fmt: skip
    parser.add_argument("--tl-table", default=None, help="TL table file (default: assets/tl_table.nc)")
    parser.add_argument(
        "--optimizer", choices=("dp", "ga"), default="dp", help="speed optimiser (default dp)"
    )
    parser.add_argument(
        "--route-budget-s", type=float, default=300.0,
        help="BIT* wall-time cap (s) if above the scenario's (default 300: a busy machine)",
    )  # fmt: skip
    parser.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), help="cases to record")
    parser.add_argument("--out", default=str(HERE), help="output folder (default: this script's folder)")
    args = parser.parse_args(argv)

    from mute_console.errors import MuteError

    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    index_path = out_dir / "index.json"
    index: dict[str, Any] = json.loads(index_path.read_text()) if index_path.is_file() else {}
    recordings = {e["file"]: e for e in index.get("recordings", [])}
    try:
        for case in args.cases:
            for entry in record_case(
                case, args.tl, args.tl_table, args.optimizer, out_dir, args.route_budget_s
            ):
                recordings[entry["file"]] = entry
    except MuteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    index = {
        "about": "twin recordings of the paper's four cases; regenerate with make_recordings.py --tl ...",
        "decimation": DECIMATION,
        "recordings": [recordings[k] for k in sorted(recordings)],
    }
    tmp = index_path.with_name(index_path.name + ".tmp")
    tmp.write_text(json.dumps(index, indent=2) + "\n")
    tmp.replace(index_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
