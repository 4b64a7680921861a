"""Benchmark: simulation steps per second for C1M2 with and without the ROS 2 bridge, and publish latency.

1. Throughput: the same C1M2 voyage (one plan, analytic TL, the default step
   of leg / 10 = 44.5 s, 1000 steps) run as fast as possible three times in
   this process: without the bridge (the baseline), with the bridge and no
   subscriber, and with the bridge and a subscriber process listening to every
   output topic. Prints steps per second and the ratio to the baseline.
2. Latency: a paced run (``--real-time-factor``, default 890: 20 steps per
   wall second) with the subscriber process; for each message, the wall time
   from the simulation writing that step's stamp into the state (``clock``
   change, just before the ship and whales are published) to its receipt in
   the subscriber (``time.time()`` on the same host). Prints median, p95 and
   max per topic.

Discovery stays on this host on a private domain. Never asserts wall time.

    .venv/bin/python bench/bench_ros.py [--plan out/C1M2/plan.json] [--steps 1000] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LATENCY_TOPICS = (
    "/clock",
    "/ship/fix",
    "/ship/pose",
    "/whales/poses",
    "/whales/markers",
    "/whales/cumulative_sel",
)


def _plan(args: argparse.Namespace, scenario: Any, env: Any, field: Any) -> tuple[Any, float]:
    from mute_console.io.plan_file import load_plan
    from mute_console.planning.plan import plan_scenario

    t0 = time.perf_counter()
    if args.plan:
        plan, _doc = load_plan(args.plan, scenario, env, field)
    else:
        plan = plan_scenario(scenario, env, field, "dp")
    return plan, time.perf_counter() - t0


class Subscriber:
    """``python -m mute_console.ros.client`` in its own process, printing what it receives."""

    def __init__(self, domain_id: int, topics: tuple[str, ...] | None = None) -> None:
        cmd = [sys.executable, "-m", "mute_console.ros.client", "--domain-id", str(domain_id),
               "--duration", "600", "--idle-exit", "3"]  # fmt: skip
        if topics:
            cmd += ["--topics", *topics]
        self.process = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True)
        assert self.process.stdout is not None
        ready = self.process.stdout.readline()
        if '"ready"' not in ready:
            raise RuntimeError(f"subscriber did not start: {ready!r}")

    def lines(self) -> list[dict[str, Any]]:
        out, _ = self.process.communicate(timeout=600)
        return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def _run(
    scenario: Any, env: Any, field: Any, plan: Any, steps: int, *, ros: bool, domain_id: int,
    subscriber: bool, real_time_factor: float | None = None,
) -> dict[str, Any]:  # fmt: skip
    from mute_console.sim.runner import Simulation
    from mute_console.sim.state import TwinState

    state = TwinState()
    sim = Simulation(state, scenario, env=env, field=field, plan=plan, real_time_factor=real_time_factor)
    written: dict[float, float] = {}
    state.subscribe("clock", lambda _t, t_s: written.__setitem__(round(t_s, 6), time.time()))
    bridge = sub = None
    if ros:
        from mute_console.ros.bridge import RosBridge

        bridge = RosBridge(state, domain_id=domain_id).start()
    if subscriber:
        sub = Subscriber(domain_id, topics=LATENCY_TOPICS if real_time_factor else None)
        time.sleep(3.0)  # discovery: let the subscriber match every publisher before stepping
    sim.clock.resync()  # pace from here, not from before the discovery wait
    t0 = time.perf_counter()
    n = 0
    while n < steps and sim.step():
        n += 1
    wall_s = time.perf_counter() - t0
    counts = bridge.published_counts() if bridge is not None else {}
    received = sub.lines() if sub is not None else []
    if bridge is not None:
        bridge.close()
    out: dict[str, Any] = {"steps": n, "wall_s": wall_s, "steps_per_s": n / wall_s}
    if ros:
        out["published"] = int(sum(counts.values()))
    if sub is not None:
        out["received"] = len(received)
        latency: dict[str, list[float]] = {}
        for item in received:
            stamp = item["stamp_s"]
            sent = written.get(round(stamp, 6)) if stamp is not None else None
            if sent is not None:
                latency.setdefault(item["topic"], []).append(1000.0 * (item["received_s"] - sent))
        out["latency_ms"] = {
            t: {"n": len(v), "median": float(np.median(v)), "p95": float(np.percentile(v, 95)), "max": max(v)}
            for t, v in latency.items()
        }
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(ROOT / "scenarios" / "C1M2.yaml"))
    parser.add_argument("--plan", default=None, help="plan.json of the scenario (default: plan now with DP)")
    parser.add_argument("--steps", type=int, default=1000, help="steps per throughput run")
    parser.add_argument("--latency-steps", type=int, default=300, help="steps of the paced latency run")
    parser.add_argument("--real-time-factor", type=float, default=890.0, help="pace of the latency run")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain_id = 150 + os.getpid() % 50
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)

    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.data.environment import load_environment
    from mute_console.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    env = load_environment()
    field = field_by_name("analytic", scenario.environment.source_depth_m)
    plan, plan_s = _plan(args, scenario, env, field)

    common = {"domain_id": domain_id}
    base = _run(scenario, env, field, plan, args.steps, ros=False, subscriber=False, **common)
    bridge = _run(scenario, env, field, plan, args.steps, ros=True, subscriber=False, **common)
    listened = _run(scenario, env, field, plan, args.steps, ros=True, subscriber=True, **common)
    paced = _run(
        scenario, env, field, plan, args.latency_steps, ros=True, subscriber=True,
        real_time_factor=args.real_time_factor, **common,
    )  # fmt: skip
    result = {
        "scenario": scenario.name,
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "load_1min": os.getloadavg()[0],
        },
        "plan_s": plan_s,
        "without_bridge": base,
        "with_bridge": bridge,
        "with_bridge_and_subscriber": listened,
        "ratio_with_bridge": bridge["steps_per_s"] / base["steps_per_s"],
        "ratio_with_bridge_and_subscriber": listened["steps_per_s"] / base["steps_per_s"],
        "paced_latency": paced,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{scenario.name}: {args.steps} steps per run (load {result['machine']['load_1min']:.1f})")
    print(f"  without bridge             {base['steps_per_s']:8.1f} steps/s")
    print(
        f"  with bridge                {bridge['steps_per_s']:8.1f} steps/s  "
        f"(x{result['ratio_with_bridge']:.2f}; {bridge['published']} messages)"
    )
    print(
        f"  with bridge + subscriber   {listened['steps_per_s']:8.1f} steps/s  "
        f"(x{result['ratio_with_bridge_and_subscriber']:.2f}; {listened['received']} received)"
    )
    print(
        f"  latency, paced at {args.real_time_factor:g}x ({paced['steps_per_s']:.1f} steps/s), "
        "stamp -> receipt:"
    )
    for topic, v in paced["latency_ms"].items():
        print(
            f"    {topic:26s} median {v['median']:6.2f} ms  p95 {v['p95']:6.2f} ms  "
            f"max {v['max']:6.2f} ms  n {v['n']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
