"""Adiabatic modes and Bellhop against RAM PE on real table radials, band by band, and their cost.

For table sources in the Strait of Georgia, Boundary Pass, Haro Strait and Juan de Fuca
(the longest radial of each within ``--radius-km``), band TL at the table's ten receiver
depths and its ranges from

* ``adiabatic-modes`` (the table's low-band model, table options),
* ``bellhop-multiband`` (the table's ray model and options, ``image`` mode),
* ``ram-pe`` (the full-wave reference: coupled, range dependent),

all three band-averaged over ``--frequencies`` frequencies per band except Bellhop
(its own sub-band Lloyd patterns). Reported: |model - PE| per band and per depth, and
CPU seconds per radial per band. The figure shows the Haro Strait radial.

    nice -n 10 .venv/bin/python bench/bench_modes.py [--bands 12.5 25 50 80 125] [--frequencies 4]
        [--out docs/results/modes_vs_pe.json] [--figure docs/figures/modes_vs_pe_haro.png]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
from _figures import Curve, radial_tl_figure  # bench/_figures.py (the script folder is on sys.path)
from numpy.typing import NDArray

from mute_console.acoustics.propagation import (
    ModesBellhopModel,
    RadialEnvironment,
    band_transmission_loss,
    get_model,
)
from mute_console.acoustics.tl_table.geometry import radials_for_source, source_positions
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS, bands_from_nominal
from mute_console.data.environment import load_environment

RELEVANT_TL_DB = 100.0
"""Cells where PE's band TL is at most this (dB): a ship's 170-180 dB band source level stays above
about 70-80 dB re 1 uPa there, the band's ambient level in these channels; beyond it errors do not
reach a whale's SEL."""
PLACES_KM = {"Strait of Georgia": 40.0, "Boundary Pass": 95.0, "Haro Strait": 115.0, "Juan de Fuca": 200.0}
"""Table sources used, by along-track distance from the berth (km)."""


def _cpu_s() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _stats(d: NDArray[np.float64]) -> dict[str, float | int]:
    """|difference| statistics (dB); a cell where one model has a field and the other none counts as
    ``no_field_in_one``, not in the statistics."""
    one = int(np.sum(np.isinf(d)))
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"n": 0, "no_field_in_one": one}
    return {
        "n": int(d.size),
        "no_field_in_one": one,
        "median_abs_db": round(float(np.median(np.abs(d))), 2),
        "p95_abs_db": round(float(np.percentile(np.abs(d), 95)), 2),
        "bias_db": round(float(np.median(d)), 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bands", type=float, nargs="+", default=[12.5, 25.0, 50.0, 80.0, 125.0])
    ap.add_argument("--frequencies", type=int, default=4, help="frequencies per band for PE and the modes")
    ap.add_argument("--radius-km", type=float, default=30.0)
    ap.add_argument("--out", default="docs/results/modes_vs_pe.json")
    ap.add_argument("--figure", default="docs/figures/modes_vs_pe_haro.png")
    args = ap.parse_args()
    env = load_environment()
    settings = DEFAULT_TL_SETTINGS.with_changes(radius_km=args.radius_km)
    table_model = get_model(
        settings.model, **{**settings.model_options_dict, "modes_frequencies_per_band": args.frequencies}
    )
    assert isinstance(table_model, ModesBellhopModel)  # the shipped table's hybrid
    models = {
        "adiabatic-modes": table_model.modes,
        "bellhop": table_model.rays,
        "ram-pe": get_model("ram-pe", frequencies_per_band=args.frequencies),
    }
    sources = source_positions(env, settings)
    ranges_all = settings.ranges_m()
    depths = np.asarray(settings.depths_m)
    report: dict[str, Any] = {
        "bands_hz": args.bands,
        "frequencies_per_band": args.frequencies,
        "radials": [],
        "by_band": {},
        "by_depth": {},
    }
    diffs: dict[str, list[NDArray[np.float64]]] = {"adiabatic-modes": [], "bellhop": []}
    relevant: list[NDArray[np.bool_]] = []
    cpu: dict[str, float] = dict.fromkeys(models, 0.0)
    haro: tuple[RadialEnvironment, NDArray[np.float64], dict[str, NDArray[np.float64]], float] | None = None
    for place, km in PLACES_KM.items():
        src = min(sources, key=lambda s: abs(s.along_track_m - km * 1000.0))
        radials = [r for r in radials_for_source(env, settings, src) if r.env is not None]
        radial = max(radials, key=lambda r: r.end_m)
        renv = radial.env
        assert renv is not None
        r = ranges_all[ranges_all <= renv.max_range_m]
        tl: dict[str, NDArray[np.float64]] = {}
        for name, model in models.items():
            t = _cpu_s()
            if name == "bellhop":
                tl[name] = band_transmission_loss(
                    model, renv, bands_from_nominal(args.bands), r, depths, mode="image"
                )
            else:
                tl[name] = np.stack(
                    [
                        band_transmission_loss(model, renv, bands_from_nominal([f]), r, depths, mode="image")[
                            0
                        ]
                        for f in args.bands
                    ]
                )
            cpu[name] += _cpu_s() - t
        for name in diffs:
            diffs[name].append(tl[name] - tl["ram-pe"])
        relevant.append(tl["ram-pe"] <= RELEVANT_TL_DB)
        report["radials"].append(
            {
                "place": place,
                "along_track_km": round(src.along_track_m / 1000, 1),
                "lat": round(src.lat, 5),
                "lon": round(src.lon, 5),
                "bearing_deg": radial.bearing_deg,
                "length_km": round(renv.max_range_m / 1000, 2),
                "water_depth_m": [round(float(renv.depth_m.min()), 1), round(float(renv.depth_m.max()), 1)],
                "modes_minus_pe": _stats(diffs["adiabatic-modes"][-1]),
                "bellhop_minus_pe": _stats(diffs["bellhop"][-1]),
                "modes_minus_pe_where_pe_tl_le_100_db": _stats(diffs["adiabatic-modes"][-1][relevant[-1]]),
                "bellhop_minus_pe_where_pe_tl_le_100_db": _stats(diffs["bellhop"][-1][relevant[-1]]),
            }
        )
        print(json.dumps(report["radials"][-1]), flush=True)
        if place == "Haro Strait":
            haro = (renv, r, tl, radial.bearing_deg)
    for name in diffs:
        key = f"{name}_minus_pe"
        report["by_band"][key] = {
            f"{f:g} Hz": _stats(np.concatenate([d[ib].ravel() for d in diffs[name]]))
            for ib, f in enumerate(args.bands)
        }
        report["by_band"][key + "_where_pe_tl_le_100_db"] = {
            f"{f:g} Hz": _stats(
                np.concatenate([d[ib][m[ib]] for d, m in zip(diffs[name], relevant, strict=True)])
            )
            for ib, f in enumerate(args.bands)
        }
        report["by_depth"][key] = {
            f"{z:g} m": _stats(np.concatenate([d[:, iz].ravel() for d in diffs[name]]))
            for iz, z in enumerate(depths)
        }
    n = len(PLACES_KM) * len(args.bands)
    report["cpu_s_per_radial_per_band"] = {k: round(v / n, 3) for k, v in cpu.items()}
    report["note"] = (
        "modes CPU includes solving their nodes on first use; the table shares the nodes over all its radials"
    )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps({k: report[k] for k in ("by_band", "cpu_s_per_radial_per_band")}, indent=1))
    if haro is not None:
        _figure(Path(args.figure), *haro, depths, args.bands)


def _figure(
    path: Path,
    renv: RadialEnvironment,
    r: NDArray[np.float64],
    tl: dict[str, NDArray[np.float64]],
    bearing: float,
    depths: NDArray[np.float64],
    bands: list[float],
) -> None:
    curves = [
        Curve("RAM PE (reference)", tl["ram-pe"], "k", 1.4),
        Curve("adiabatic modes", tl["adiabatic-modes"], "C0", 1.0),
        Curve("Bellhop (image mode)", tl["bellhop"], "C3", 0.8),
    ]
    radial_tl_figure(
        path, renv, r, depths, bands, [f for f in (25.0, 50.0, 80.0) if f in bands] or bands[:3], curves,
        f"Haro Strait radial, bearing {bearing:g} deg",
        "Band TL from a 6 m source: adiabatic modes and Bellhop against RAM PE",
    )  # fmt: skip


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"{time.perf_counter() - t0:.0f} s")
