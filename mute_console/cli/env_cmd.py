"""``mute env``: the real-data environment (``info``: summary; ``map``: overview figure)."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import Any

from mute_console.cli._args import int_in
from mute_console.cli._output import add_json_flag, print_json
from mute_console.outputs import FIGURE_SUFFIXES, atomic_path, check_output_file
from mute_console.paths import PROJECT_ROOT

DEFAULT_MAP = PROJECT_ROOT / "docs" / "figures" / "map.png"


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("env", help="the real Salish Sea environment (bathymetry, lanes, SSP, sightings)")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True

    info = actions.add_parser("info", help="summarise the environment (builds the cached grid on first use)")
    info.add_argument("--rebuild", action="store_true", help="rebuild the cached grid and lanes")
    add_json_flag(info)
    info.set_defaults(func=_info)

    mp = actions.add_parser("map", help="draw the overview map (bathymetry, lanes, sightings, scenarios)")
    mp.add_argument("--out", type=Path, default=DEFAULT_MAP, help=f"output PNG (default {DEFAULT_MAP})")
    mp.add_argument("--scenarios", type=Path, default=None, help="folder of scenario YAML files to mark")
    mp.add_argument("--dpi", type=int_in(10, 600), default=150, help="resolution (dots per inch)")
    mp.set_defaults(func=_map)


def _load(rebuild: bool = False) -> Any:
    from mute_console.data.bathymetry import grid_cache_path
    from mute_console.data.environment import DEFAULT_ENVIRONMENT, load_environment

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    path = grid_cache_path(DEFAULT_ENVIRONMENT.grid)
    if rebuild or not path.is_file():
        print(f"building the bathymetry grid and lanes into {path.parent} (once, ~10 s) ...", file=sys.stderr)
    return load_environment(rebuild=rebuild)


def _info(args: argparse.Namespace) -> int:
    env = _load(args.rebuild)
    info = env.info()
    if args.json:
        print_json(info)
        return 0
    g, la, sg, sp = info["grid"], info["lanes"], info["sightings"], info["ssp"]
    ll, xy, c = g["extent_lonlat_deg"], g["extent_utm_m"], sg["counts"]
    d0, d1 = g["depth_range_m"]
    sources = ", ".join(f"{k} {100 * v:.1f} %" for k, v in g["depth_source_fractions"].items())
    start, end = la["start"], la["end"]
    v0, v1 = sp["cast_speed_range_m_s"]
    a0, a1 = sp["average_speed_range_m_s"]
    lines = [
        f"data: {info['data_dir']}",
        f"grid: {g['shape_ny_nx'][0]} x {g['shape_ny_nx'][1]} cells at {g['spacing_m']:g} m, {g['crs']} "
        f"({'cache' if g['loaded_from_cache'] else 'built'}: {g['cache_file']})",
        f"  extent: {ll['lat_min']:.3f}..{ll['lat_max']:.3f} N, {ll['lon_min']:.3f}..{ll['lon_max']:.3f} E; "
        f"x {xy['xmin']:.0f}..{xy['xmax']:.0f} m, y {xy['ymin']:.0f}..{xy['ymax']:.0f} m",
        f"  depth: {d0:.1f}..{d1:.1f} m, sea {100 * g['sea_fraction']:.1f} % of cells; depth from {sources}",
        f"lanes: outbound centreline {la['centreline_length_nm']:.2f} NM from {start['name']} "
        f"({start['lat']:.4f}, {start['lon']:.4f}) to ({end['lat']:.4f}, {end['lon']:.4f}); "
        f"{100 * la['completed_fraction']:.0f} % of it completed; corridor {la['corridor_area_km2']:.0f} km2 "
        f"in {la['corridor_parts']} part(s)",
        f"sightings: {sg['points_kept']} positions from {sg['encounters_kept']} SRKW encounters kept of "
        f"{c['encounters_total']}; dropped encounters: not SRKW {c['encounters_dropped_not_srkw']}, "
        f"no ecotype {c['encounters_dropped_no_ecotype']}, duplicate {c['encounters_dropped_duplicate']}, "
        f"negative duration {c['encounters_dropped_negative_duration']} "
        f"({c['encounters_duration_fixed_12h']} fixed +12 h), no valid position "
        f"{c['encounters_dropped_no_valid_position']}; dropped positions: missing "
        f"{c['points_dropped_missing_or_invalid']}, outside grid {c['points_dropped_outside_grid']}, "
        f"on land {c['points_dropped_on_land']}",
        f"ssp: {len(sp['casts'])} casts ({', '.join(x['name'] for x in sp['casts'])}), "
        f"{v0:.2f}..{v1:.2f} m/s over 0..{sp['data_max_depth_m']:.0f} m; "
        f"average {a0:.2f}..{a1:.2f} m/s, 0..{sp['average_depth_range_m'][1]:.0f} m",
        f"loaded in {info['timings_s']['total']:.2f} s",
    ]
    print("\n".join(lines))
    return 0


def _map(args: argparse.Namespace) -> int:
    from mute_console.data.mapfig import render_map, scenario_endpoints

    out = check_output_file(args.out, "--out", FIGURE_SUFFIXES)
    env = _load()
    with atomic_path(out) as tmp:
        render_map(env, tmp, scenario_endpoints(args.scenarios), dpi=args.dpi)
    print(f"wrote {out}")
    return 0
