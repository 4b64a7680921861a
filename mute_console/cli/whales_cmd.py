"""``mute whales``: the SRKW whale model (``sample``: tracks as JSON or text; ``map``: density figure)."""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from mute_console.cli._args import float_in, int_in, positive
from mute_console.cli._output import add_json_flag, print_json
from mute_console.errors import MuteError
from mute_console.outputs import FIGURE_SUFFIXES, atomic_path, check_output_file
from mute_console.paths import PROJECT_ROOT

DEFAULT_FIGURE = PROJECT_ROOT / "docs" / "figures" / "whales_kde.png"
MAX_WHALES = 1000
MAX_HOURS = 100.0
MAX_SAMPLES = 5_000_000
"""Most (whale, time) samples one command makes: --n x (--hours / --step-s)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from mute_console.whales.motion import MOTION_NAMES

    parser = sub.add_parser("whales", help="the SRKW whale model: KDE placement, depth and motion")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True

    def common(p: argparse.ArgumentParser, n: int, motion: str) -> None:
        p.add_argument("--n", type=int_in(1, MAX_WHALES), default=n, help=f"number of whales (default {n})")
        p.add_argument(
            "--seed",
            type=int_in(0, 2**32 - 1),
            default=1,
            help="random seed (placement and motion; default 1)",
        )
        p.add_argument(
            "--hours", type=positive(MAX_HOURS, "h"), default=12.0, help="track duration (h, default 12)"
        )
        p.add_argument(
            "--motion", choices=MOTION_NAMES, default=motion, help=f"motion model (default {motion})"
        )
        p.add_argument(
            "--step-s",
            type=float_in(1, 3600, "s"),
            default=60.0,
            help="time step of the tracks (s, default 60)",
        )
        p.add_argument(
            "--max-depth-m",
            type=float_in(1, 300, "m", lo_open=True),
            default=100.0,
            help="clip of sampled depths (m; TL table range, default 100)",
        )

    sample = actions.add_parser("sample", help="sample whales from the KDE and print their tracks")
    common(sample, 5, "linear")
    sample.add_argument(
        "--every",
        type=int_in(1, 1_000_000),
        default=1,
        help="print every k-th time step (the last one is always printed)",
    )
    add_json_flag(sample)
    sample.set_defaults(func=_sample)

    mp = actions.add_parser(
        "map", help="draw the KDE with the sightings and sampled tracks over the coastline"
    )
    common(mp, 8, "linear")
    mp.add_argument("--out", type=Path, default=DEFAULT_FIGURE, help=f"output PNG (default {DEFAULT_FIGURE})")
    mp.add_argument("--dpi", type=int_in(10, 600), default=150, help="resolution (dots per inch)")
    mp.add_argument(
        "--grid-step",
        type=int_in(1, 50),
        default=2,
        help="draw the density on every k-th grid cell (default 2: 400 m)",
    )
    mp.set_defaults(func=_map)


def _validate(args: argparse.Namespace) -> None:
    n_times = math.ceil(args.hours * 3600.0 / args.step_s) + 1
    if args.n * n_times > MAX_SAMPLES:
        raise MuteError(
            f"--n {args.n} whales x {n_times} time steps (--hours {args.hours:g} / --step-s {args.step_s:g}) "
            f"is more than {MAX_SAMPLES} samples; use fewer whales, fewer hours or a longer step"
        )


def _times(hours: float, step_s: float) -> np.ndarray:
    end = hours * 3600.0
    t = np.arange(0.0, end, step_s)
    return np.append(t, end) if end - t[-1] > 1e-9 * end else t


def _run(args: argparse.Namespace) -> tuple[Any, Any, Any, Any]:
    from mute_console.data.environment import load_environment
    from mute_console.whales import habitat_for, motion_model, sample_whales, simulate_tracks, whale_density

    _validate(args)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    env = load_environment()
    density = whale_density(env)
    habitat = habitat_for(env)
    initial = sample_whales(
        env, args.n, args.seed, density=density, max_depth_m=args.max_depth_m, habitat=habitat
    )
    tracks = simulate_tracks(
        initial, _times(args.hours, args.step_s), motion_model(args.motion), habitat, seed=args.seed
    )
    return env, density, habitat, tracks


def _sample(args: argparse.Namespace) -> int:
    from mute_console.whales import SRKW_DEPTH
    from mute_console.whales.motion import motion_model, motion_summary

    _, density, habitat, tracks = _run(args)
    kde = density.summary()
    if args.json:
        print_json(
            {
                "n_whales": tracks.n_whales,
                "seed": args.seed,
                "hours": args.hours,
                "step_s": args.step_s,
                "motion": tracks.motion,
                "bandwidth_m": density.bandwidth_m,
                "kde": kde,
                "depth_model": {**SRKW_DEPTH.summary(), "max_depth_m": args.max_depth_m},
                "motion_model": motion_summary(motion_model(args.motion)),
                "min_seabed_m": habitat.min_seabed_m,
                "whales": tracks.to_json(every=args.every),
            }
        )
        return 0
    lat, lon = tracks.latlon()
    dist = tracks.distance_m()
    print(
        f"KDE bandwidth {density.bandwidth_m:.0f} m (grouped {density.n_folds}-fold CV, mean held-out "
        f"log-density {kde['cv_mean_log_density_per_km2']:.3f} ln/km2, {density.n_points} sightings)"
    )
    print(f"{tracks.n_whales} whales, {tracks.motion} motion, {args.hours:g} h in {tracks.n_times - 1} steps")
    print(
        f"{'id':>3} {'start lat':>10} {'start lon':>11} {'end lat':>9} {'end lon':>11} "
        f"{'depth m':>8} {'km':>6} {'turns':>5}"
    )
    for w in range(tracks.n_whales):
        print(
            f"{w + 1:>3} {lat[w, 0]:>10.5f} {lon[w, 0]:>11.5f} {lat[w, -1]:>9.5f} {lon[w, -1]:>11.5f} "
            f"{tracks.depth_m[w, 0]:>8.1f} {dist[w] / 1000:>6.1f} {tracks.avoidance_events[w]:>5d}"
        )
    return 0


def _map(args: argparse.Namespace) -> int:
    from mute_console.whales.figure import render_whale_map

    out = check_output_file(args.out, "--out", FIGURE_SUFFIXES)
    env, density, habitat, tracks = _run(args)
    with atomic_path(out) as tmp:
        render_whale_map(
            env, density, habitat, tracks, tmp, max_depth_m=args.max_depth_m, step_cells=args.grid_step,
            dpi=args.dpi,
        )  # fmt: skip
    print(f"wrote {out}")
    return 0
