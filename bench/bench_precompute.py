"""Benchmark: TL-table precompute, Dask scaling (2 local workers vs 1), per-source cost, budget projection.

Scaling: the same small real-Bellhop job (a few sources of the outbound lane,
few radials, short radius, all 30 bands) runs on a Dask ``LocalCluster`` with
1 and with 2 single-threaded worker processes, and on the local process pool
with 1 (in-process) and 2 workers; the table prints wall times and the
speed-up ratios measured in this run (2 workers vs 1), and the mean per-source
worker time. Never asserts wall time. On a shared machine the ratio shows how
much of the second core the job really got.

``--budget``: fits the per-radial cost of the precompute model against radial
length on a stratified sample of real radials (CPU seconds including the
Bellhop subprocesses, which is robust to other load on the machine), checks
the fit on the sample, and projects the core-hours, wall time on ``--cores``
and file size of candidate table settings (the shipped default first) from
their exact geometry (every source's radial lengths and wet receivers).

    .venv/bin/python bench/bench_precompute.py [--quick] [--budget [--sample N]]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import tempfile
import time
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from mute_console.acoustics.propagation import available_models, band_transmission_loss, get_model
from mute_console.acoustics.tl_table import DEFAULT_TL_SETTINGS, TLTableSettings, precompute, quantise_tl
from mute_console.acoustics.tl_table.geometry import Radial, radials_for_source, source_positions
from mute_console.data.environment import Environment, load_environment


def fastest_model() -> str:
    """The multi-band Bellhop model if registered, else the per-band one."""
    return "bellhop-multiband" if "bellhop-multiband" in available_models() else "bellhop"


def _cpu_s() -> float:
    """CPU seconds of this process and its finished children (Bellhop runs)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


# ---------------------------------------------------------------- scaling
def scaling(quick: bool) -> None:
    from distributed import Client, LocalCluster

    settings = DEFAULT_TL_SETTINGS.with_changes(
        model=fastest_model(),
        spacing_km=20.0,
        start_km=60.0,
        max_sources=3 if quick else 4,
        n_radials=4 if quick else 6,
        radius_km=6.0 if quick else 8.0,
    )
    print(
        f"job: {settings.max_sources} sources x {settings.n_radials} radials x {len(settings.bands)} bands, "
        f"{settings.radius_km:g} km, model {settings.model}; {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs (load average {os.getloadavg()[0]:.1f})"
    )
    rows: list[tuple[str, float, float]] = []
    with tempfile.TemporaryDirectory(prefix="bench-tl-") as tmp:
        for n in (1, 2):
            with (
                LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cl,
                Client(cl) as client,
            ):
                client.run(lambda: __import__("mute_console.acoustics.tl_table.worker"))  # warm imports
                t0 = time.perf_counter()
                rep = precompute(settings, Path(tmp) / f"dask{n}.nc", scheduler=client, progress=False)
                rows.append(
                    (f"dask LocalCluster, {n} worker(s)", time.perf_counter() - t0, rep.mean_source_s)
                )
        for n in (1, 2):
            t0 = time.perf_counter()
            rep = precompute(settings, Path(tmp) / f"pool{n}.nc", workers=n, progress=False)
            label = "in-process (workers=1)" if n == 1 else f"process pool, {n} workers"
            rows.append((label, time.perf_counter() - t0, rep.mean_source_s))
    print(f"\n{'backend':34} {'wall s':>7} {'s/source':>9} {'speed-up':>8}")
    for k, (label, wall, per) in enumerate(rows):
        base = rows[k - k % 2][1]
        print(f"{label:34} {wall:7.1f} {per:9.2f} {base / wall:8.2f}")
    print(
        f"\nDask 2 workers vs 1: x{rows[0][1] / rows[1][1]:.2f}; local pool 2 vs 1: "
        f"x{rows[2][1] / rows[3][1]:.2f} (ideal 2.00 on 2 idle cores)"
    )


# ---------------------------------------------------------------- budget
def _geometry(env: Environment, s: TLTableSettings) -> list[list[Radial]]:
    return [radials_for_source(env, s, src) for src in source_positions(env, s)]


def _wet_cells(s: TLTableSettings, radials: list[Radial]) -> int:
    ranges, depths = s.ranges_m(), np.asarray(s.depths_m)
    return sum(int(r.env.water_mask(ranges, depths).sum()) for r in radials if r.env is not None) * len(
        s.bands
    )


def budget(sample: int, cores: int, options: dict[str, Any] | None) -> None:
    env = load_environment()
    base = DEFAULT_TL_SETTINGS.with_changes(model=fastest_model())
    if options is not None:
        base = base.with_changes(model_options=tuple(options.items()))
    model = get_model(base.model, **base.model_options_dict)
    probe = base.with_changes(spacing_km=10.0, offsets_km=(-1.5, 0.0, 1.5), max_sources=None)
    pool = [r for rads in _geometry(env, probe) for r in rads if r.env is not None]
    lengths = np.array([r.end_m for r in pool]) / 1000.0
    order = np.argsort(lengths)
    picks = [pool[int(order[q])] for q in np.unique(np.linspace(0, len(pool) - 1, sample).astype(int))]
    ranges, depths = base.ranges_m(), np.asarray(base.depths_m)
    print(
        f"model {base.model} {base.model_options_dict or '(default options)'}; {len(base.bands)} bands, "
        f"{ranges.size} ranges, {depths.size} depths; {len(picks)} radials up to {lengths.max():.0f} km "
        f"(load average {os.getloadavg()[0]:.1f})"
    )
    L, cpu, wall, wet, codes = [], [], [], [], []
    for r in picks:
        if r.env is None:  # the pool holds wet radials only
            raise RuntimeError(f"radial at bearing {r.bearing_deg:g} deg has no environment")
        c0, w0 = _cpu_s(), time.perf_counter()
        tl = band_transmission_loss(model, r.env, base.bands, ranges, depths, mode=base.mode)
        cpu.append(_cpu_s() - c0)
        wall.append(time.perf_counter() - w0)
        L.append(r.end_m / 1000.0)
        codes.append(quantise_tl(tl, base.tl_quantum_db))
        wet.append(int(np.isfinite(tl).sum()))
    La, ca = np.array(L), np.array(cpu)
    A = np.column_stack([np.ones_like(La), La, La**2])
    coef, *_ = np.linalg.lstsq(A, ca, rcond=None)
    print(f"\n{'L km':>6} {'cpu s':>6} {'wall s':>6} {'fit s':>6}")
    for x, c, w in zip(La, ca, wall, strict=True):
        print(f"{x:6.1f} {c:6.2f} {w:6.2f} {coef @ [1, x, x * x]:6.2f}")
    print(
        f"per-radial CPU fit: {coef[0]:.3f} + {coef[1]:.4f} L + {coef[2]:.6f} L^2 s (L in km); "
        f"sample total {ca.sum():.1f} s CPU, {sum(wall):.1f} s wall"
    )
    # HDF5-like chunks of 8 radials, byte shuffle of the int16 codes, zlib level 6 (as the table)
    nbytes = 0
    for k in range(0, len(codes), 8):
        chunk = np.ascontiguousarray(np.stack(codes[k : k + 8]))
        nbytes += len(zlib.compress(chunk.view(np.uint8).reshape(-1, 2).T.tobytes(), 6))
    bytes_per_wet = nbytes / max(sum(wet), 1)
    print(f"compressed TL: {bytes_per_wet:.3f} bytes per wet cell (int16, {base.tl_quantum_db:g} dB, zlib 6)")

    candidates: list[tuple[str, TLTableSettings]] = [("default", base)]
    for spacing, offsets, radials, radius in (
        (2.0, (0.0,), 36, 100.0),
        (2.5, (0.0,), 36, 100.0),
        (3.0, (-1.5, 0.0, 1.5), 36, 100.0),
        (4.0, (-1.5, 0.0, 1.5), 36, 100.0),
        (3.0, (0.0,), 72, 100.0),
        (2.0, (0.0,), 36, 50.0),
    ):
        s = base.with_changes(spacing_km=spacing, offsets_km=offsets, n_radials=radials, radius_km=radius)
        if s != base:
            candidates.append((f"{spacing:g} km, offsets {'/'.join(f'{o:g}' for o in offsets)}", s))
    print(
        f"\n{'candidate':28} {'radials':>7} {'radius':>6} {'sources':>7} {'core-h':>7} "
        f"{f'wall h ({cores} cores)':>16} {'file MB':>8}"
    )
    for label, s in candidates:
        geo = _geometry(env, s)
        lens = np.array([r.end_m / 1000.0 for rads in geo for r in rads if r.env is not None])
        core_s = float(np.sum(coef[0] + coef[1] * lens + coef[2] * lens**2))
        wet_total = sum(_wet_cells(s, rads) for rads in geo)
        print(
            f"{label:28} {s.n_radials:7d} {s.radius_km:6.0f} {len(geo):7d} {core_s / 3600:7.2f} "
            f"{core_s / cores / 3600:16.2f} {wet_total * bytes_per_wet / 1e6:8.1f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller scaling job")
    parser.add_argument("--budget", action="store_true", help="fit the per-radial cost and project tables")
    parser.add_argument("--sample", type=int, default=16, help="sample radials for --budget")
    parser.add_argument("--cores", type=int, default=2, help="cores assumed by the wall-time projection")
    parser.add_argument("--model-options", type=json.loads, help="JSON, e.g. '{\"beams\": 8000}'")
    args = parser.parse_args()
    if args.budget:
        budget(args.sample, args.cores, args.model_options)
    else:
        scaling(args.quick)


if __name__ == "__main__":
    main()
