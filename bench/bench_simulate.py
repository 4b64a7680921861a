"""Benchmark: digital-twin simulation steps per second on C1M2, headless (and, when registered, over ROS 2).

The case: scenario C1M2 (Star Kirkenes, five moving whales, 100 legs, 1000
steps of 44.5 s), the plan from ``--plan plan.json`` (``mute plan --out``) or
planned here with the DP, the analytic TL field unless ``--tl`` says
otherwise. Each variant runs the whole voyage as fast as it can on a fresh
:class:`TwinState` and reports steps per second and simulated seconds per
wall second.

Baseline, measured in the same run: the same voyage's exposure computed in
one vectorised batch by the planner (``voyage_exposure`` over all 1000
samples, plus the whale tracks by ``simulate_tracks``), which is what the
stepped twin computes one step at a time. The ratio is the cost of stepping
(agents, state snapshots, notifications). Also reported: the cost of one
:meth:`Playback.at` call (the console's time scrubbing).

Variants live in :data:`VARIANTS`: ``headless`` and ``ros`` (the same run with
the ROS 2 bridge publishing every topic; ``bench/bench_ros.py`` adds subscribers
and latency). Never asserts wall time.

    .venv/bin/python bench/bench_simulate.py [--plan out/C1M2/plan.json] [--variant headless] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mute_console.acoustics.tl_field import TransmissionLossField, field_by_name
from mute_console.data.environment import Environment, load_environment
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.exposure import sample_voyage
from mute_console.planning.plan import SUBSTEPS, Plan, plan_scenario, scenario_exposure
from mute_console.scenario import Scenario, load_scenario
from mute_console.sim.playback import Playback
from mute_console.sim.runner import Simulation
from mute_console.sim.state import TwinState
from mute_console.whales import whales_for_scenario


@dataclass(frozen=True)
class BenchCase:
    """What every variant simulates."""

    scenario: Scenario
    env: Environment
    field: TransmissionLossField
    plan: Plan


Variant = Callable[[BenchCase], dict[str, Any]]
VARIANTS: dict[str, Variant] = {}
"""Name -> function running the whole voyage once and returning at least ``steps`` and ``wall_s``."""


def variant(name: str) -> Callable[[Variant], Variant]:
    """Register a variant under ``name``."""

    def register(fn: Variant) -> Variant:
        VARIANTS[name] = fn
        return fn

    return register


def run_simulation(case: BenchCase, state: TwinState) -> dict[str, Any]:
    """Run the whole voyage on ``state``; steps, wall time (s) and the run's J_s."""
    sim = Simulation(state, case.scenario, env=case.env, field=case.field, plan=case.plan)
    t0 = time.perf_counter()
    summary = sim.run()
    wall = time.perf_counter() - t0
    return {"steps": summary["steps"], "wall_s": wall, "j_s_db": summary["j_s_db"]}


@variant("headless")
def headless(case: BenchCase) -> dict[str, Any]:
    """The core alone, no subscribers."""
    return run_simulation(case, TwinState())


@variant("ros")
def ros(case: BenchCase) -> dict[str, Any]:
    """The core with the ROS 2 bridge publishing every step (no subscriber; rclpy imported here only)."""
    from mute_console.ros.bridge import RosBridge

    state = TwinState()
    with RosBridge(state, domain_id=int(os.environ.get("ROS_DOMAIN_ID", 90 + os.getpid() % 100))):
        return run_simulation(case, state)


def batch_baseline(case: BenchCase) -> dict[str, Any]:
    """The planner's batch computation of the same voyage: whale tracks + vectorised exposure."""
    t0 = time.perf_counter()
    samples = sample_voyage(case.plan.optimal, SUBSTEPS)
    tracks = whales_for_scenario(case.scenario, case.env, samples.times_s)
    exposure = scenario_exposure(case.scenario, samples, tracks, case.field)
    wall = time.perf_counter() - t0
    return {"steps": int(samples.times_s.size), "wall_s": wall, "j_s_db": exposure.j_s_db}


def playback_cost(case: BenchCase, calls: int = 2000) -> dict[str, float]:
    """Build time of :class:`Playback` (s) and mean time of one ``at`` call (ms)."""
    t0 = time.perf_counter()
    pb = Playback.from_plan(case.plan)
    build = time.perf_counter() - t0
    times = np.random.default_rng(0).uniform(pb.start_s, pb.end_s, calls)
    t0 = time.perf_counter()
    for t in times:
        pb.at(float(t))
    return {"build_s": build, "at_ms": (time.perf_counter() - t0) / calls * 1000.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(SCENARIOS_DIR / "C1M2.yaml"))
    parser.add_argument(
        "--plan", default=None, help="plan.json from `mute plan --out` (default: plan with DP)"
    )
    parser.add_argument("--tl", default="analytic", choices=("analytic", "bellhop", "auto"))
    parser.add_argument("--variant", action="append", default=None, help="variant(s) to run (default: all)")
    parser.add_argument("--repeat", type=int, default=2, help="runs per variant (best is reported)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    env = load_environment()
    field = field_by_name(args.tl, scenario.environment.source_depth_m)
    t0 = time.perf_counter()
    if args.plan:
        from mute_console.io.plan_file import load_plan

        plan, _ = load_plan(args.plan, scenario, env, field)
    else:
        plan = plan_scenario(scenario, env, field, optimizer="dp")
    case = BenchCase(scenario, env, field, plan)
    plan_s = time.perf_counter() - t0

    names = args.variant or list(VARIANTS)
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variant(s) {', '.join(unknown)}; choose from {', '.join(VARIANTS)}")
    base = min((batch_baseline(case) for _ in range(args.repeat)), key=lambda r: r["wall_s"])
    sim_h = plan.optimal.eta_h
    results: dict[str, dict[str, Any]] = {}
    for name in names:
        r = min((VARIANTS[name](case) for _ in range(args.repeat)), key=lambda r: r["wall_s"])
        r["steps_per_s"] = r["steps"] / r["wall_s"]
        r["simulated_s_per_wall_s"] = sim_h * 3600.0 / r["wall_s"]
        r["slowdown_vs_batch"] = r["wall_s"] / base["wall_s"]
        r["j_s_minus_batch_db"] = r["j_s_db"] - base["j_s_db"]
        results[name] = r
    ref = results.get("headless")
    if ref is not None:
        for r in results.values():
            r["ratio_vs_headless"] = r["steps_per_s"] / ref["steps_per_s"]
    pb = playback_cost(case)
    doc = {
        "case": f"{scenario.name}: {plan.optimal.n_legs} legs x {SUBSTEPS} steps, "
        f"{plan.whales.n_whales} whales, {sim_h:.2f} h, propagation {field.name}",
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "plan_s": plan_s,
        "batch_baseline": {**base, "samples_per_s": base["steps"] / base["wall_s"]},
        "variants": results,
        "playback": pb,
    }
    if args.json:
        print(json.dumps(doc, indent=2))
        return
    print(doc["case"])
    print(
        f"  batch baseline (planner, vectorised): {base['wall_s']:.3f} s, "
        f"{base['steps'] / base['wall_s']:.0f} samples/s, J_s {base['j_s_db']:.3f} dB"
    )
    for name, r in results.items():
        extra = (
            f", {r['ratio_vs_headless']:.2f} x headless"
            if "ratio_vs_headless" in r and name != "headless"
            else ""
        )
        print(
            f"  {name}: {r['steps_per_s']:.0f} steps/s ({r['wall_s']:.2f} s for {r['steps']} steps, "
            f"{r['simulated_s_per_wall_s']:.0f} x real time), {r['slowdown_vs_batch']:.1f} x the batch time, "
            f"J_s - batch {r['j_s_minus_batch_db']:+.1e} dB{extra}"
        )
    print(f"  playback: build {pb['build_s'] * 1000:.1f} ms, at() {pb['at_ms']:.3f} ms per call")


if __name__ == "__main__":
    main()
