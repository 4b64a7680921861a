"""RAM PE (``ram-pe``, easypyram) against KRAKEN on flat waveguides and Bellhop on a Haro Strait radial.

1. Flat waveguides (reference_check.WAVEGUIDES: 50/100/240 m, sand/gravel),
   receivers 1-100 m, ranges 0.2-20 km, the low bands: band TL of ram-pe and of
   the next table's Bellhop settings (two-ended surface images, ``image``)
   against band-averaged KRAKENC modes (12 frequencies per band), error by band.
2. One real Haro Strait radial of the table geometry: band TL of both models,
   CPU time per radial per band (Bellhop: one arrivals run for every band,
   divided by the band count), and the figure docs/figures/pe_vs_bellhop_haro.png.

    nice -n 10 .venv/bin/python bench/bench_pe.py [--bands 12.5 25 50 100 200 400] [--pe-frequencies 6]
        [--skip-flat] [--out docs/results/pe_compare.json]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from _figures import Curve, radial_tl_figure  # bench/_figures.py (the script folder is on sys.path)
from numpy.typing import NDArray

from mute_console.acoustics.propagation import (
    RadialEnvironment,
    RamPEModel,
    band_transmission_loss,
    get_model,
)
from mute_console.acoustics.reference_check import RECEIVER_DEPTHS_M, WAVEGUIDES, run_case
from mute_console.acoustics.tl_table.geometry import radials_for_source, source_positions, ssp_arrays
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS, bands_from_nominal
from mute_console.data.environment import Environment, load_environment

BELLHOP_NEXT = DEFAULT_TL_SETTINGS.with_changes(
    depths_m=(1.0, 2.0, 4.0, 8.0, 12.0, 20.0, 30.0, 50.0, 75.0, 100.0),
    model_options=(("method", "arrivals"), ("min_beams", 2000), ("max_beams", 4000)),
    mode="image",
)
"""Bellhop with the shipped table's band mode and receiver depths, at a bench-sized beam count."""


def _cpu_s() -> float:
    """CPU time (s) of this process and its finished children (Bellhop runs as a child process)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _abs_stats(d: np.ndarray) -> dict[str, float | int]:
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"n": 0}
    return {
        "n": int(d.size),
        "median_abs_db": round(float(np.median(np.abs(d))), 2),
        "p95_abs_db": round(float(np.percentile(np.abs(d), 95)), 2),
        "bias_db": round(float(np.median(d)), 2),
    }


def flat_comparison(
    env: Environment, bands_hz: list[float], pe_frequencies: int, names: list[str] | None = None
) -> dict[str, Any]:
    ssp_z, ssp_c = ssp_arrays(env, DEFAULT_TL_SETTINGS)
    bands = bands_from_nominal(bands_hz)
    pe_settings = DEFAULT_TL_SETTINGS.with_changes(
        model="ram-pe", mode="image", frequencies_per_band=pe_frequencies
    )
    rows: dict[str, list[np.ndarray]] = {"ram-pe": [], "bellhop-image": []}
    cpu: dict[str, float] = {"ram-pe": 0.0, "bellhop-image": 0.0}
    per_depth: dict[str, dict[str, list[np.ndarray]]] = {k: {} for k in rows}
    guides = [g for g in WAVEGUIDES if names is None or g.name in names]
    for guide in guides:
        for name, settings in (("ram-pe", pe_settings), ("bellhop-image", BELLHOP_NEXT)):
            t = _cpu_s()
            res = run_case(guide, settings, bands, ssp_z, ssp_c, frequencies_per_band=12)
            cpu[name] += _cpu_s() - t
            ok = np.isfinite(res.reference_db) & (res.reference_db <= 160.0)
            diff = np.where(ok, res.model_db - res.reference_db, np.nan)  # [band, depth, range]
            rows[name].append(diff)
            for iz, z in enumerate(res.depths_m):
                per_depth[name].setdefault(f"{z:g} m", []).append(diff[:, iz, :].ravel())
        print(f"flat {guide.name} done", flush=True)
    out: dict[str, Any] = {
        "waveguides": [g.name for g in guides],
        "bands_hz": bands_hz,
        "pe_frequencies_per_band": pe_frequencies,
        "kraken_frequencies_per_band": 12,
        "cpu_s_incl_kraken": {k: round(v, 1) for k, v in cpu.items()},
        "by_band": {},
        "by_depth": {},
    }
    for name in rows:
        stacked = [np.stack([d[ib].ravel() for d in rows[name]]) for ib in range(len(bands_hz))]
        out["by_band"][name] = {
            f"{f:g} Hz": _abs_stats(s.ravel()) for f, s in zip(bands_hz, stacked, strict=True)
        }
        out["by_depth"][name] = {k: _abs_stats(np.concatenate(v)) for k, v in per_depth[name].items()}
        out["overall_" + name] = _abs_stats(np.concatenate([d.ravel() for d in rows[name]]))
    return out


def haro_radial(env: Environment, bands_hz: list[float], pe_frequencies: int, figure: Path) -> dict[str, Any]:
    settings = BELLHOP_NEXT.with_changes(radius_km=30.0)
    sources = source_positions(env, settings)
    src = min(sources, key=lambda s: abs(s.along_track_m - 115_000.0))
    radials = radials_for_source(env, settings, src)
    radial = max((r for r in radials if r.env is not None), key=lambda r: r.end_m)
    renv = radial.env
    if renv is None:  # chosen among the radials with an environment
        raise RuntimeError(f"radial at bearing {radial.bearing_deg:g} deg has no environment")
    ranges = settings.ranges_m()
    ranges = ranges[ranges <= renv.max_range_m]
    depths = np.asarray(settings.depths_m)
    bellhop = get_model(settings.model, **settings.model_options_dict)
    t = _cpu_s()
    tl_b_all = band_transmission_loss(bellhop, renv, settings.bands, ranges, depths, mode="image")
    bell_cpu = _cpu_s() - t
    idx = [int(np.argmin(np.abs(settings.bands.nominal_hz - f))) for f in bands_hz]
    tl_b = tl_b_all[idx]
    pe = get_model("ram-pe", frequencies_per_band=pe_frequencies)
    if not isinstance(pe, RamPEModel):  # last_cpu_s below is RamPEModel's
        raise TypeError(f"model 'ram-pe' is {type(pe).__name__}, expected RamPEModel")
    pe.transmission_loss(renv, [50.0], ranges[:3], depths[:2], volume_absorption=False)  # compile once
    tl_p = np.empty_like(tl_b)
    pe_cpu: list[float] = []
    for ib in range(len(bands_hz)):
        one = bands_from_nominal([bands_hz[ib]])
        tl_p[ib] = band_transmission_loss(pe, renv, one, ranges, depths, mode="image")[0]
        pe_cpu.append(round(pe.last_cpu_s, 2))
        print(f"haro {bands_hz[ib]:g} Hz: PE {pe_cpu[-1]} s", flush=True)
    diff = tl_b - tl_p
    out = {
        "source": {
            "along_track_km": round(src.along_track_m / 1000, 1),
            "lat": round(src.lat, 5),
            "lon": round(src.lon, 5),
        },
        "bearing_deg": radial.bearing_deg,
        "radial_length_km": round(renv.max_range_m / 1000, 2),
        "water_depth_m": {
            "min": round(float(renv.depth_m.min()), 1),
            "max": round(float(renv.depth_m.max()), 1),
        },
        "pe_cpu_s_per_band": dict(zip([f"{f:g} Hz" for f in bands_hz], pe_cpu, strict=True)),
        "bellhop_cpu_s_all_30_bands": round(bell_cpu, 2),
        "bellhop_cpu_s_per_band": round(bell_cpu / len(settings.bands), 3),
        "bellhop_minus_pe_by_band": {f"{f:g} Hz": _abs_stats(diff[ib]) for ib, f in enumerate(bands_hz)},
        "bellhop_minus_pe_by_depth": {f"{z:g} m": _abs_stats(diff[:, iz]) for iz, z in enumerate(depths)},
    }  # fmt: skip
    _figure(figure, renv, ranges, depths, bands_hz, tl_b, tl_p, out)
    return out


def _figure(
    path: Path,
    renv: RadialEnvironment,
    ranges: NDArray[np.float64],
    depths: NDArray[np.float64],
    bands_hz: list[float],
    tl_b: NDArray[np.float64],
    tl_p: NDArray[np.float64],
    meta: dict[str, Any],
) -> None:
    src = meta["source"]
    radial_tl_figure(
        path, renv, ranges, depths, bands_hz,
        [f for f in (25.0, 63.0, 160.0, 400.0) if f in bands_hz] or bands_hz[:4],
        [Curve("Bellhop (image mode)", tl_b), Curve("RAM PE (band average)", tl_p)],
        f"Haro Strait radial, bearing {meta['bearing_deg']:g} deg",
        f"Band TL from a 6 m source at {src['lat']:.3f} N {-src['lon']:.3f} W: Bellhop vs RAM PE",
    )  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bands", type=float, nargs="+", default=[12.5, 25.0, 50.0, 100.0, 200.0, 400.0])
    ap.add_argument("--pe-frequencies", type=int, default=6)
    ap.add_argument("--skip-flat", action="store_true")
    ap.add_argument("--skip-haro", action="store_true")
    ap.add_argument("--waveguides", nargs="*", help="names like '100 m sand' (default: all six)")
    ap.add_argument("--figure", default="docs/figures/pe_vs_bellhop_haro.png")
    ap.add_argument("--out", default="docs/results/pe_compare.json")
    args = ap.parse_args()
    env = load_environment()
    report: dict[str, Any] = {"receiver_depths_m": list(RECEIVER_DEPTHS_M)}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not args.skip_haro:
        report["haro_radial"] = haro_radial(env, args.bands, args.pe_frequencies, Path(args.figure))
        print(json.dumps(report["haro_radial"], indent=1), flush=True)
        out.write_text(json.dumps(report, indent=1))
    if not args.skip_flat:
        report["flat_vs_kraken"] = flat_comparison(env, args.bands, args.pe_frequencies, args.waveguides)
        print(json.dumps(report["flat_vs_kraken"], indent=1))
    out.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
