"""BELLHOP3D around islands against the Nx2D table: ship positions in the archipelago and the M1 whale.

Runs the real bellhop3d.exe in full 3-D (and, as the baseline of the same run,
its Nx2D mode on the same inputs) at three ship positions (Strait of Georgia
exit, Boundary Pass, Haro Strait abeam Sidney Island) and at the C1M1 whale
(reciprocal run), compares with the shipped table's surrogate at the
receivers the table marks as "no field", prints the numbers and the 3-D/Nx2D
CPU ratio, and writes docs/results/bellhop3d_compare.json (+ .npz arrays).

    nice -n 10 .venv/bin/python bench/bench_bellhop3d.py [--bands 50 200 1000] [--azimuth-beams 180]
        [--elevation-beams 81] [--positions 0 1 2] [--no-whale] [--out docs/results/bellhop3d_compare]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mute_console.acoustics.bellhop3d import Run3D
from mute_console.acoustics.island_shadows import SHIP_POSITIONS, compare_position, whale_exposure
from mute_console.acoustics.tl_field import field_by_name
from mute_console.acoustics.tl_table.geometry import ssp_arrays
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS, bands_from_nominal
from mute_console.data.environment import load_environment

M1_WHALE = (48.646343, -123.313054)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bands", type=float, nargs="+", default=[50.0, 200.0, 1000.0])
    ap.add_argument("--azimuth-beams", type=int, default=180)
    ap.add_argument("--elevation-beams", type=int, default=81)
    ap.add_argument("--radius-km", type=float, default=20.0)
    ap.add_argument("--whale-radius-km", type=float, default=30.0)
    ap.add_argument("--positions", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--control-bands", type=float, nargs="*", default=[200.0])
    ap.add_argument("--no-whale", action="store_true")
    ap.add_argument("--out", default="docs/results/bellhop3d_compare")
    args = ap.parse_args()

    env = load_environment()
    field = field_by_name("bellhop")
    bands = bands_from_nominal(args.bands)
    ssp = ssp_arrays(env, DEFAULT_TL_SETTINGS)
    run = Run3D(
        ranges_m=np.arange(200.0, 1000.0 * args.radius_km + 1.0, 200.0),
        bearings_deg=np.arange(0.0, 360.0, 2.0),
        depths_m=np.array([1.0, 8.0]),
        elevation_beams=args.elevation_beams,
        azimuth_beams=args.azimuth_beams,
    )
    report: dict = {
        "bands_hz": args.bands,
        "beams": {"elevation": run.elevation_beams, "max_elevation_deg": run.max_elevation_deg,
                  "azimuth": run.azimuth_beams, "step_m": run.step_m},
        "receivers": {"ranges_m": [float(run.ranges_m[0]), float(run.ranges_m[-1]), 200.0],
                      "bearing_step_deg": 2.0, "depths_m": run.depths_m.tolist()},
        "table": "assets/tl_table.nc (shipped, semicoherent Nx2D, 36 radials)",
        "positions": [],
    }  # fmt: skip
    arrays: dict[str, np.ndarray] = {}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for i in args.positions:
        pos = SHIP_POSITIONS[i]
        t = time.perf_counter()
        control = bands_from_nominal(args.control_bands) if args.control_bands else None
        res = compare_position(env, field, pos, bands, run, ssp, control_bands=control)
        a = res.pop("_arrays")
        for k, v in a.items():
            if v is not None:
                arrays[f"p{i}_{k}"] = v
        res["wall_s_total"] = round(time.perf_counter() - t, 1)
        if "cpu_s_nx2d" in res:
            ratio = sum(res["cpu_s_3d_at_control_bands"]) / max(sum(res["cpu_s_nx2d"]), 1e-9)
            res["cpu_ratio_3d_over_nx2d"] = round(ratio, 2)
            print(f"{pos.name}: BELLHOP3D 3-D / Nx2D CPU time = {ratio:.2f}")
        report["positions"].append(res)
        print(json.dumps(res, indent=1))
        out.with_suffix(".json").write_text(json.dumps(report, indent=1))
        # allow_pickle spelled out (numpy's default) so that mypy maps **arrays to the arrays only
        np.savez_compressed(out.with_suffix(".npz"), allow_pickle=True, **arrays)
    if not args.no_whale:
        from mute_console.acoustics.source_levels.jomopans_echo import band_levels_db
        from mute_console.planning.baseline import baseline_voyage
        from mute_console.planning.exposure import sample_voyage
        from mute_console.scenario import load_scenario

        sc = load_scenario("scenarios/C1M1.yaml")
        samples = sample_voyage(baseline_voyage(sc, env), substeps=10)
        source = band_levels_db(sc.ship.je_class, samples.speed_kn, sc.ship.length_m, bands)
        whale_run = Run3D(
            ranges_m=np.arange(200.0, 1000.0 * args.whale_radius_km + 1.0, 200.0),
            bearings_deg=np.arange(0.0, 360.0, 2.0),
            depths_m=np.array([sc.environment.source_depth_m]),
            source_depth_m=1.0,
            elevation_beams=args.elevation_beams,
            azimuth_beams=args.azimuth_beams,
        )
        whale = whale_exposure(
            env, field, M1_WHALE, 1.0, samples.ship_xy_m, samples.dt_s, source, bands, whale_run, ssp
        )
        series = whale.pop("_series")
        arrays.update({f"whale_{k}": v for k, v in series.items()})
        arrays["whale_times_s"] = samples.times_s
        whale["voyage"] = "C1M1 synthetic baseline (lane centreline), 100 legs x 10 samples"
        whale["whale"] = {"lat": M1_WHALE[0], "lon": M1_WHALE[1], "depth_m": 1.0}
        whale["radius_km"] = args.whale_radius_km
        report["m1_whale"] = whale
        print(json.dumps(whale, indent=1))
    out.with_suffix(".json").write_text(json.dumps(report, indent=1))
    np.savez_compressed(out.with_suffix(".npz"), allow_pickle=True, **arrays)


if __name__ == "__main__":
    main()
