"""``mute run``: the main headless job on a scenario (what ``make run`` starts).

Loads the real environment, validates the scenario against it, builds the
baseline voyage, places the whales, computes the ship's JOMOPANS-ECHO source
levels and the whales' received levels and SEL over the voyage, then prints a
summary and writes the voyage figure. Propagation (``--tl``) is the Bellhop
table's surrogate when ``assets/tl_table.nc`` exists, else the analytic
spreading-plus-absorption floor; every output names the one used.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mute_console.cli._args import int_in
from mute_console.cli._output import add_json_flag, add_tl_flags, print_json, tl_field_from_args
from mute_console.paths import SCENARIOS_DIR

MAX_EXPOSURE_SAMPLES = 2_000_000
"""Most (whale, time) exposure samples one run computes: whales x legs x ``--substeps``."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("run", help="run the headless voyage assessment of a scenario and write figures")
    parser.add_argument("--scenario", default=str(SCENARIOS_DIR / "C1M2.yaml"), help="scenario YAML file")
    parser.add_argument(
        "--out", default="out", help="folder for the figures (default: out/); they go in OUT/<scenario name>/"
    )
    parser.add_argument(
        "--substeps", type=int_in(1, 100), default=10, help="exposure samples per leg (default 10)"
    )
    add_tl_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from mute_console.acoustics.source_levels import ship_source_levels
    from mute_console.data.environment import load_environment
    from mute_console.data.geo import utm_to_latlon
    from mute_console.errors import MuteError
    from mute_console.io.ais import read_ais
    from mute_console.outputs import atomic_path, check_output_dir, inside, short
    from mute_console.planning.baseline import baseline_voyage
    from mute_console.planning.exposure import sample_voyage
    from mute_console.planning.plan import scenario_exposure
    from mute_console.plots.voyage import plot_voyages
    from mute_console.scenario import load_scenario
    from mute_console.scenario_checks import check_against_environment
    from mute_console.whales import whales_for_scenario
    from mute_console.whales.ids import whale_id

    timings: dict[str, float] = {}
    t = time.perf_counter()
    scenario = load_scenario(args.scenario)
    n_samples = scenario.whales.n_whales * scenario.voyage.n_legs * args.substeps
    if n_samples > MAX_EXPOSURE_SAMPLES:
        raise MuteError(
            f"--substeps {args.substeps}: {scenario.whales.n_whales} whales x {scenario.voyage.n_legs} "
            f"legs x {args.substeps} is more than {MAX_EXPOSURE_SAMPLES} exposure samples; use fewer substeps"
        )
    out = inside(check_output_dir(args.out), scenario.name, "name")
    check_output_dir(out)
    env = load_environment()
    check_against_environment(scenario, env)
    timings["environment_s"] = time.perf_counter() - t

    t = time.perf_counter()
    voyage = baseline_voyage(scenario, env, read_ais)
    samples = sample_voyage(voyage, args.substeps)
    tracks = whales_for_scenario(scenario, env, samples.times_s)
    timings["voyage_and_whales_s"] = time.perf_counter() - t

    t = time.perf_counter()
    field = tl_field_from_args(args, scenario.environment.source_depth_m)
    ship = scenario.ship
    exposure = scenario_exposure(scenario, samples, tracks, field)
    timings["exposure_s"] = time.perf_counter() - t

    t = time.perf_counter()
    figure = out / "baseline.png"
    with atomic_path(figure) as tmp:
        title = f"{scenario.name}: {short(scenario.description, 80)}"
        plot_voyages(env, [voyage], [exposure], tracks.xy_m, tmp, title=title)
    timings["figures_s"] = time.perf_counter() - t

    closest_km = np.min(np.linalg.norm(tracks.xy_m - samples.ship_xy_m[None], axis=-1), axis=1) / 1000
    start_lat, start_lon = utm_to_latlon(*tracks.xy_m[:, 0, :].T)
    sl = ship_source_levels(ship.je_class, ship.length_m, field.bands).broadband_db(voyage.speeds_kn)
    result = {
        "scenario": scenario.name,
        "ship": {"name": ship.name, "je_class": ship.je_class, "length_m": ship.length_m},
        "baseline": {
            "label": voyage.label,
            "synthetic": voyage.synthetic,
            "eta_h": voyage.eta_h,
            "tdt_nm": voyage.tdt_nm,
            "speed_kn": {"min": float(voyage.speeds_kn.min()), "max": float(voyage.speeds_kn.max())},
            "source_level_broadband_db": {"min": float(sl.min()), "max": float(sl.max())},
            "j_s_db": exposure.j_s_db,
        },
        "whales": [
            {
                "id": whale_id(w),
                "start": {"lat": float(start_lat[w]), "lon": float(start_lon[w])},
                "closest_approach_km": float(closest_km[w]),
                "max_spl_db": float(exposure.received_db[w].max()),
                "sel_db": float(exposure.sel_db[w]),
            }
            for w in range(tracks.xy_m.shape[0])
        ],
        "propagation": field.name,
        "figure": str(figure),
        "timings_s": timings,
    }
    if args.json:
        print_json(result)
        return 0
    b = result["baseline"]
    print(f"{scenario.name}: {ship.name} ({ship.je_class}, {ship.length_m:.1f} m), {voyage.label}")
    print(f"  ETA {b['eta_h']:.2f} h, TDT {b['tdt_nm']:.2f} NM, speeds {b['speed_kn']['min']:.1f}-"
          f"{b['speed_kn']['max']:.1f} kn, source level {b['source_level_broadband_db']['min']:.1f}-"
          f"{b['source_level_broadband_db']['max']:.1f} dB re 1 uPa m")  # fmt: skip
    for w in result["whales"]:
        print(
            f"  {w['id']}: closest approach {w['closest_approach_km']:.2f} km, "
            f"max SPL {w['max_spl_db']:.1f} dB re 1 uPa, SEL {w['sel_db']:.2f} dB re 1 uPa^2 h"
        )
    print(f"  J_s = {exposure.j_s_db:.2f} dB re 1 uPa^2 h  (propagation: {field.name})")
    print(f"  figure: {figure}")
    return 0
