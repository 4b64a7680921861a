"""Why the optimal fuel of a trade-off need not fall as the ETA grows: the DP's quiet-leg speeds.

For each ETA the voyage is planned as ``mute tradeoff`` does (exact DP, the route of the
scenario's ETA). The legs that together carry 0.1 % of the whales' energy (the "quiet"
legs, far from every whale) are listed with their speed range; each run of consecutive
quiet legs is then sailed at its mean speed (same distance and time, so the rest of the
voyage is unchanged) and J_s (dB re 1 uPa^2 h) and fuel (t, the admiralty estimate) are
recomputed. Writes ``docs/results/tradeoff_fuel_<scenario>.json``:

    MUTE_DATA_DIR=../shared/data nice -n 10 .venv/bin/python tools/tradeoff_fuel.py C1M1
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from mute_console.acoustics.tl_field import field_by_name
from mute_console.data.environment import load_environment
from mute_console.outputs import write_text_atomic
from mute_console.paths import PROJECT_ROOT, SCENARIOS_DIR
from mute_console.planning.exposure import sample_voyage
from mute_console.planning.fuel import FuelModel
from mute_console.planning.plan import SUBSTEPS, scenario_exposure
from mute_console.planning.speed.problem import Route
from mute_console.planning.tradeoff import eta_tradeoff
from mute_console.scenario import load_scenario
from mute_console.voyage import KN_M_S, Voyage

COMMAND = "MUTE_DATA_DIR=../shared/data nice -n 10 .venv/bin/python tools/tradeoff_fuel.py"
QUIET_SHARE = 0.001
"""The quiet legs together carry at most this share of the whales' energy (-)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="C1M1")
    parser.add_argument("--etas", nargs="+", type=float, default=[12.36, 12.61, 12.86, 13.11, 13.36, 13.61])
    args = parser.parse_args()
    sc = load_scenario(SCENARIOS_DIR / f"{args.scenario}.yaml")
    env = load_environment()
    field = field_by_name("auto", sc.environment.source_depth_m)
    fuel = FuelModel.for_scenario(sc)
    t = eta_tradeoff(sc, args.etas, env, field)
    rows: list[dict[str, Any]] = []
    for eta, plan in sorted(t.plans.items()):
        v, e = plan.optimal, plan.optimal_exposure
        power = np.where(np.isfinite(e.received_db), 10.0 ** (e.received_db / 10.0), 0.0)
        leg_energy = power.sum(axis=0).reshape(v.n_legs, SUBSTEPS).sum(axis=1)
        share = leg_energy / leg_energy.sum()
        order = np.argsort(share)
        quiet = np.zeros(v.n_legs, bool)
        quiet[order[np.cumsum(share[order]) <= QUIET_SHARE]] = True
        smooth = v.speeds_kn.copy()
        edges = np.flatnonzero(np.diff(np.r_[False, quiet, False].astype(int)))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            smooth[a:b] = smooth[a:b].mean()
        route = Route.from_xy(plan.route.waypoints_xy_m)
        along = np.r_[0.0, np.cumsum(smooth * KN_M_S * np.diff(v.times_s))]
        w = Voyage(
            v.times_s, route.point_at(np.minimum(along, route.length_m)), smooth, label="quiet runs at mean"
        )
        ew = scenario_exposure(plan.scenario, sample_voyage(w, SUBSTEPS), plan.whales, field)
        constant = Voyage(v.times_s, v.xy_m, np.full(v.n_legs, v.tdt_nm / v.eta_h))
        rows.append(
            {
                "eta_h": eta,
                "j_s_db": e.j_s_db,
                "fuel_t": fuel.fuel_t(v),
                "legs_at_min_speed": int(np.sum(v.speeds_kn <= sc.ship.speed_min_kn + 1e-6)),
                "quiet_legs": int(quiet.sum()),
                "quiet_leg_speed_kn": [float(v.speeds_kn[quiet].min()), float(v.speeds_kn[quiet].max())],
                "quiet_runs_at_mean_j_s_db": ew.j_s_db,
                "quiet_runs_at_mean_fuel_t": fuel.fuel_t(w),
                "constant_speed_fuel_t": fuel.fuel_t(constant),
            }
        )
    doc = {
        "scenario": sc.name,
        "propagation": field.name,
        "quiet_share": QUIET_SHARE,
        "units": {"eta_h": "h", "j_s_db": "dB re 1 uPa^2 h", "fuel_t": "t", "speed": "kn"},
        "rows": rows,
        "command": f"{COMMAND} {sc.name} --etas {' '.join(f'{e:g}' for e in args.etas)}",
    }
    out = PROJECT_ROOT / "docs" / "results" / f"tradeoff_fuel_{sc.name}.json"
    write_text_atomic(out, json.dumps(doc, indent=1) + "\n")
    print(out)


if __name__ == "__main__":
    main()
