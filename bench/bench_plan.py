"""``mute plan`` wall time per stage, and the GA's gap to the exact DP per scenario.

For each case (default: the four paper cases) the scenario is planned once with
:func:`plan_scenario` (BIT* route + the paper's GA), which reports its stage times
(baseline, route, speed tables, speed optimisation). The same speed problem (same route,
whales and tables) is then solved by the DP reference, so the two optimisers are compared
on identical inputs. Printed per case:

* stage times (s) and each stage's share of the total (ratios within the run, since these
  machines are shared and noisy);
* J_s of the GA and of the DP (dB re 1 uPa^2 h) and the gap GA - DP (dB; goal <= 0.1);
* the GA's time over the DP's (ratio).

Usage: ``python bench/bench_plan.py [--cases C1M2 C1M1 ...] [--tl auto|analytic|bellhop]
[--population N] [--json]``. Goals from issue 4: a full C1M2 plan under 60 s on 2 cores,
GA within 0.1 dB of DP.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from mute_console.acoustics.tl_field import field_by_name
from mute_console.data.environment import load_environment
from mute_console.planning.plan import SUBSTEPS, plan_scenario
from mute_console.planning.speed import optimise_speeds, speed_problem_for_scenario
from mute_console.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
CASES = ("C1M1", "C1M2", "C2M1", "C2M2")


def bench_case(name: str, tl: str, population: int | None) -> dict[str, object]:
    """Plan one case with the GA, then solve its speed problem with the DP (times in s, J_s in dB)."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    if population is not None:
        scenario = scenario.model_copy(
            update={"optimizer": scenario.optimizer.model_copy(update={"population": population})}
        )
    env = load_environment()
    field = field_by_name(tl, scenario.environment.source_depth_m)
    t0 = time.perf_counter()
    plan = plan_scenario(scenario, env, field, optimizer="ga")
    wall = time.perf_counter() - t0
    problem = speed_problem_for_scenario(
        scenario, env, field, route_xy_m=plan.route.waypoints_xy_m, whales=plan.whales, substeps=SUBSTEPS
    )
    t1 = time.perf_counter()
    dp = optimise_speeds(problem, "dp")
    dp_s = time.perf_counter() - t1
    stages = {k: v for k, v in plan.timings_s.items() if k != "total_s"}
    total = sum(stages.values())
    return {
        "case": name,
        "propagation": field.name,
        "population": scenario.optimizer.population,
        "wall_s": wall,
        "stages_s": stages,
        "stage_share": {k: v / total for k, v in stages.items()},
        "ga_j_s_db": plan.speed.j_s_db,
        "dp_j_s_db": dp.j_s_db,
        "ga_minus_dp_db": plan.speed.j_s_db - dp.j_s_db,
        "ga_over_dp_time": stages["speed_optimise_s"] / max(dp_s, 1e-9),
        "dp_s": dp_s,
        "delta_j_s_db": plan.delta_j_s_db,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--tl", default="auto", help="TL field: auto (the table if shipped), bellhop, analytic")
    ap.add_argument("--population", type=int, help="GA population (default: the scenario's, 1000)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [bench_case(c, args.tl, args.population) for c in args.cases]
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    for r in rows:
        stages = ", ".join(
            f"{k.removesuffix('_s')} {v:.1f} s ({r['stage_share'][k]:.0%})"  # type: ignore[index]
            for k, v in r["stages_s"].items()  # type: ignore[attr-defined]
        )
        head = f"{r['case']} ({r['propagation']}, population {r['population']})"
        print(f"{head}: wall {r['wall_s']:.1f} s; {stages}")
        print(
            f"    J_s GA {r['ga_j_s_db']:.3f} dB, DP {r['dp_j_s_db']:.3f} dB, gap GA-DP "
            f"{r['ga_minus_dp_db']:+.3f} dB (goal <= 0.1); GA/DP time x{r['ga_over_dp_time']:.1f}"
        )


if __name__ == "__main__":
    main()
