"""Seabed sensitivity: the C1 ship's received level 2 km away in Haro Strait at 8 m depth, per seabed.

Direct runs of the default table's model (adiabatic modes below 100 Hz, Bellhop arrivals with
surface images at both ends above; for a seabed with shear, which the modes do not take, Bellhop
in every band, as each row's ``model`` says) on 36 radials from a ship at 48.5583 N, 123.2036 W
(Haro Strait), one run per seabed choice: each uniform half-space of ``SEABED_TYPES`` and the
regional model. Prints, per choice, the broadband received level (dB re 1 uPa) at 2 km and 8 m
depth on every radial where that point is water: median and range over bearings, and the change
from uniform sand.

``--elastic`` adds three elastic half-spaces that are not in the regional model, to show what a
rock seabed would do: ``limestone`` and ``basalt`` (Jensen et al. 2011, table 1.3: c_p 3000 and
5250 m/s, c_s 1500 and 2500 m/s, 2.4 and 2.7 g/cm3, 0.1 / 0.2 dB per wavelength), bracketing the
Cretaceous sandstones and shales under the islands (refraction P speeds 3.6-4.2 km/s in the
Strait of Georgia, White 1983), and ``soft rock, c_s 1200`` (c_p 2400 m/s, 2.2 g/cm3, 0.2 / 0.5
dB per wavelength), a hypothetical rock whose shear speed is just below the water's, the regime
in which shear conversion makes every bottom bounce lossy (Duncan et al. 2013, JASA 134,
207-215).

    .venv/bin/python bench/bench_seabed.py [--elastic] [--json] [--out docs/results/seabed_sensitivity.json]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _report import save_report  # bench/_report.py (the script folder is on sys.path)

from mute_console.acoustics.bands import power_sum_db
from mute_console.acoustics.propagation import ModesBellhopModel, band_transmission_loss, get_model
from mute_console.acoustics.source_levels import M_PER_FT, Ship
from mute_console.acoustics.source_levels import get_model as get_source_model
from mute_console.acoustics.tl_table.geometry import SourcePosition, radials_for_source
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS
from mute_console.data.environment import load_environment, point_xy
from mute_console.data.seabed import SEABED_TYPES, Seabed

SHIP_LAT, SHIP_LON = 48.5583, -123.2036
RANGE_M, DEPTH_M = 2000.0, 8.0
ELASTIC: dict[str, Seabed] = {
    "limestone": Seabed(
        compressional_speed_m_s=3000.0,
        shear_speed_m_s=1500.0,
        density_g_cm3=2.4,
        compressional_attenuation_db_per_wavelength=0.1,
        shear_attenuation_db_per_wavelength=0.2,
    ),
    "basalt": Seabed(
        compressional_speed_m_s=5250.0,
        shear_speed_m_s=2500.0,
        density_g_cm3=2.7,
        compressional_attenuation_db_per_wavelength=0.1,
        shear_attenuation_db_per_wavelength=0.2,
    ),
    "soft rock, c_s 1200": Seabed(
        compressional_speed_m_s=2400.0,
        shear_speed_m_s=1200.0,
        density_g_cm3=2.2,
        compressional_attenuation_db_per_wavelength=0.2,
        shear_attenuation_db_per_wavelength=0.5,
    ),
}
"""Elastic half-spaces of ``--elastic`` (module doc)."""
OPTIONS = DEFAULT_TL_SETTINGS.model_options_dict


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--elastic", action="store_true", help="add the elastic rock half-spaces (module doc)")
    args = ap.parse_args()
    env = load_environment()
    x, y = point_xy(SHIP_LAT, SHIP_LON)
    depth = float(env.grid.depth_xy(np.array([x]), np.array([y]))[0])
    source = SourcePosition(0, x, y, SHIP_LAT, SHIP_LON, 0.0, 0.0, 0.0, depth)
    ship = Ship(ship_class="other", speed_kn=12.7, length_m=684.97 * M_PER_FT)  # 684.97 ft
    bands = DEFAULT_TL_SETTINGS.bands
    sl = get_source_model("jomopans-echo").band_levels_db(ship, bands)
    table_model = get_model(DEFAULT_TL_SETTINGS.model, **OPTIONS)
    assert isinstance(table_model, ModesBellhopModel)  # the shipped table's hybrid
    models = {DEFAULT_TL_SETTINGS.model: table_model, "bellhop-multiband": table_model.rays}
    choices: dict[str, dict[str, object]] = {name: {"seabed": bed} for name, bed in SEABED_TYPES.items()}
    choices["salish-sea-regions"] = {"seabed_model": "salish-sea-regions"}
    if args.elastic:
        choices.update({name: {"seabed": bed} for name, bed in ELASTIC.items()})
    rows: dict[str, dict[str, float | int | str]] = {}
    t0 = time.perf_counter()
    for name, change in choices.items():
        settings = DEFAULT_TL_SETTINGS.with_changes(**{"radius_km": 3.0, "seabed_model": "uniform", **change})
        elastic = settings.seabed_model == "uniform" and settings.seabed.shear_speed_m_s > 0.0
        model_name = "bellhop-multiband" if elastic else DEFAULT_TL_SETTINGS.model
        model = models[model_name]
        levels = []
        for radial in radials_for_source(env, settings, source):
            if radial.env is None or radial.env.max_range_m < RANGE_M:
                continue
            tl = band_transmission_loss(model, radial.env, bands, [RANGE_M], [DEPTH_M], mode="image")[:, 0, 0]
            if not np.any(np.isnan(tl)):  # +inf: no field in that band, nothing to add
                levels.append(float(power_sum_db(sl - tl)))
        lv = np.array(levels)
        rows[name] = {
            "model": model_name,
            "n_bearings": int(lv.size),
            "median_db": round(float(np.median(lv)), 2),
            "min_db": round(float(lv.min()), 2),
            "max_db": round(float(lv.max()), 2),
        }
    base = rows["sand"]["median_db"]
    for row in rows.values():
        row["change_from_sand_db"] = round(float(row["median_db"]) - float(base), 2)
    report = {
        "ship": {"lat": SHIP_LAT, "lon": SHIP_LON, "class": "other", "length_ft": 684.97, "speed_kn": 12.7},
        "receiver": {"range_m": RANGE_M, "depth_m": DEPTH_M},
        "model": DEFAULT_TL_SETTINGS.model,
        "model_options": OPTIONS,
        "mode": DEFAULT_TL_SETTINGS.mode,
        "broadband_received_level_db_re_1uPa": rows,
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }
    save_report(report, args.out, args.json)
    if args.json:
        return
    print(f"received level, C1 ship at 12.7 kn, {RANGE_M / 1000:g} km, {DEPTH_M:g} m depth (dB re 1 uPa)")
    for name, row in rows.items():
        print(
            f"  {name:20s} median {row['median_db']:6.1f}  ({row['min_db']:.1f}-{row['max_db']:.1f}, "
            f"{row['n_bearings']} bearings)  {row['change_from_sand_db']:+.1f} dB vs sand"
        )


if __name__ == "__main__":
    main()
