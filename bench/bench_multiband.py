"""Benchmark: all-bands-at-once Bellhop ("bellhop-multiband") against the per-band default.

For three radials - flat 200 m (50 km), a sloping radial with a ridge (50 km)
and flat 40 m shallow water (30 km) - it computes the 30 decidecade bands
(12.5 Hz - 10 kHz) at receivers 1-96 m deep every 5 m and every 100 m in
range with

* the per-band default: ``band_transmission_loss(BellhopModel(), ...)``, one
  semi-coherent Bellhop run per band;
* the multi-band model, ``method="sectors"`` (default) and ``"arrivals"``,

all with the same default beam count, and prints per band the median and 95th
percentile of |multi-band - per-band| (dB) and the speed (radials/s for 30
bands, in this single process, and the ratio multi-band / per-band measured
in the same run; wall time is never asserted). It also splits the sectors'
difference into the shared beam width (per-band runs with 10 kHz beams) and
the sector decomposition itself, and compares the low bands with KRAKENC
normal modes on flat 200 m and 40 m radials.

Then it measures what sets the cost of a precompute radial: TL error against
16000 Gaussian beams for 2000-8000 Gaussian or hat beams at 50 and 100 km and
in shallow water, the Bellhop step size, the receiver grid, and seconds per
radial for 30 bands at 25, 50 and 100 km with ``precompute_options``. CPU
times (this process plus the Bellhop children) are printed next to wall
times because other work on the machine inflates the latter.

    .venv/bin/python bench/bench_multiband.py [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import resource
import time
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import mute_console.acoustics.propagation.bellhop as bellhop_module
from mute_console.acoustics.bands import STANDARD_BANDS, BandSet
from mute_console.acoustics.propagation import (
    BellhopModel,
    BellhopMultiBandModel,
    PelagicKrakenModel,
    RadialEnvironment,
    band_transmission_loss,
    radial_band_tl,
)
from mute_console.acoustics.propagation.bellhop import default_beam_count
from mute_console.acoustics.propagation.bellhop_arrivals import (
    PRECOMPUTE_DEPTH_STEP_M,
    PRECOMPUTE_RANGE_STEP_M,
    precompute_options,
)
from mute_console.data.seabed import Seabed

DEPTHS = np.arange(1.0, 100.0, 5.0)  # 1 ... 96 m
_SSP = (np.array([0.0, 50.0, 100.0, 300.0]), np.array([1482.0, 1480.0, 1481.0, 1484.0]))


def flat_200(max_range_m: float = 50_000.0) -> RadialEnvironment:
    """Flat 200 m, weakly refracting SSP, sand (m, m/s)."""
    return RadialEnvironment(np.array([0.0, max_range_m]), np.array([200.0, 200.0]), *_SSP)


def sloping_ridge(max_range_m: float = 50_000.0) -> RadialEnvironment:
    """220 m shoaling to ~120 m, a ridge to 35 m at 40 % of the range, a basin beyond (m)."""
    r = np.linspace(0.0, max_range_m, 401)
    x = r / max_range_m
    depth = 220.0 - 100.0 * x + 25.0 * np.sin(r / 6000.0) - 150.0 * np.exp(-(((x - 0.4) / 0.03) ** 2))
    return RadialEnvironment(
        r, depth, *_SSP, seabed=Seabed(compressional_speed_m_s=1700.0, density_g_cm3=1.9)
    )


def shallow_40(max_range_m: float = 30_000.0) -> RadialEnvironment:
    """Flat 40 m, isovelocity (m, m/s)."""
    return RadialEnvironment.flat(40.0, max_range_m, 1480.0)


def _ranges(max_range_m: float, step_m: float = 100.0) -> NDArray[np.float64]:
    return np.arange(step_m, max_range_m + 0.5, step_m)


@contextlib.contextmanager
def _cpu_clock() -> Iterator[list[float]]:
    """Wall and CPU seconds (this process + finished children: the Bellhop runs) of the block."""
    out: list[float] = []

    def cpu() -> float:
        own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime

    t0, c0 = time.perf_counter(), cpu()
    yield out
    out += [time.perf_counter() - t0, cpu() - c0]


def _timed(
    fn: Callable[[], NDArray[np.float64]], repeat: int = 1
) -> tuple[float, float, NDArray[np.float64]]:
    """Best wall and CPU time (s) of ``repeat`` calls, and the result."""
    best = (np.inf, np.inf)
    result = np.empty(0)
    for _ in range(repeat):
        with _cpu_clock() as clock:
            result = fn()
        best = min(best, (clock[0], clock[1]))
    return best[0], best[1], result


def _diff_stats(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[float, float, float]:
    """Median |a-b|, p95 |a-b| and mean (a-b) in dB over cells finite in both."""
    ok = np.isfinite(a) & np.isfinite(b)
    d = a[ok] - b[ok]
    return float(np.median(np.abs(d))), float(np.percentile(np.abs(d), 95)), float(np.mean(d))


@contextlib.contextmanager
def _bellhop_env_frequency(frequency_hz: float) -> Iterator[None]:
    """Make BellhopModel write ``frequency_hz`` in every .env (sets the beams' minimum width only)."""
    original = bellhop_module.write_bellhop_files
    forced_hz = frequency_hz

    def patched(
        directory: Path, stem: str, env: RadialEnvironment, frequency_hz: float, *args: Any, **kwargs: Any
    ) -> Path:
        return original(directory, stem, env, forced_hz, *args, **kwargs)  # frequency_hz: ignored

    bellhop_module.write_bellhop_files = patched
    try:
        yield
    finally:
        bellhop_module.write_bellhop_files = original


def accuracy_and_speed(name: str, env: RadialEnvironment, bands: BandSet, decompose: bool) -> None:
    """Per-band table: multi-band (sectors, arrivals) vs the per-band default; speed ratio."""
    r = _ranges(env.max_range_m)
    beams = default_beam_count(r[-1], "semicoherent", 1.0)
    print(f"\n== {name}: {r[-1] / 1000:g} km, {env.depth_m.min():.0f}-{env.depth_m.max():.0f} m deep, "
          f"{r.size} x {DEPTHS.size} receivers, {beams} beams, {len(bands)} bands")  # fmt: skip
    t_ref, c_ref, ref = _timed(lambda: band_transmission_loss(BellhopModel(), env, bands, r, DEPTHS))
    sectors = BellhopMultiBandModel()
    t_sec, c_sec, tl_sec = _timed(lambda: band_transmission_loss(sectors, env, bands, r, DEPTHS))
    n_runs = sectors.last_run_count
    t_arr, c_arr, tl_arr = _timed(
        lambda: band_transmission_loss(BellhopMultiBandModel(method="arrivals"), env, bands, r, DEPTHS)
    )
    split: NDArray[np.float64] | None = None
    if decompose:  # per-band runs, but with the multi-band model's 10 kHz beams
        with _bellhop_env_frequency(sectors.beam_frequency_hz):
            split = band_transmission_loss(BellhopModel(), env, bands, r, DEPTHS)
    header = f"{'band Hz':>8} | {'sectors med':>11} {'p95':>5} {'mean':>5} | "
    header += f"{'arrivals med':>12} {'p95':>5} {'mean':>5}"
    if split is not None:
        header += f" | {'beam width med':>14} {'p95':>5} | {'sectors only med':>16} {'p95':>5}"
    print(header + "\n" + "-" * len(header))
    for i, nominal in enumerate(bands.nominal_hz):
        s, a = _diff_stats(tl_sec[i], ref[i]), _diff_stats(tl_arr[i], ref[i])
        row = f"{nominal:8g} | {s[0]:11.2f} {s[1]:5.2f} {s[2]:+5.2f} | {a[0]:12.2f} {a[1]:5.2f} {a[2]:+5.2f}"
        if split is not None:
            w, d = _diff_stats(split[i], ref[i]), _diff_stats(tl_sec[i], split[i])
            row += f" | {w[0]:14.2f} {w[1]:5.2f} | {d[0]:16.3f} {d[1]:5.3f}"
        print(row)
    print(
        f"speed, {len(bands)} bands: per-band {t_ref:.1f} s ({1 / t_ref:.3f} radials/s; CPU {c_ref:.1f} s), "
        f"sectors {t_sec:.2f} s ({1 / t_sec:.2f} radials/s; CPU {c_sec:.2f} s; {n_runs} Bellhop runs) = "
        f"x{t_ref / t_sec:.1f} (CPU x{c_ref / c_sec:.1f}), arrivals {t_arr:.2f} s = x{t_ref / t_arr:.1f} "
        f"(CPU x{c_ref / c_arr:.1f})"
    )


def low_bands_vs_modes(name: str, env: RadialEnvironment, bands: BandSet) -> None:
    """Flat radial: mean |TL - KRAKENC modes| (16 frequencies/band) at 5 m and deeper, ranges > 2 km."""
    r = _ranges(env.max_range_m, 250.0)
    far = r > 2000.0
    z = np.linspace(5.0, 0.9 * env.max_depth_m, 4)
    ref = band_transmission_loss(BellhopModel(), env, bands, r, z)
    multi = band_transmission_loss(BellhopMultiBandModel(), env, bands, r, z)
    modes = band_transmission_loss(
        PelagicKrakenModel(), env, bands, r, z, mode="coherent", frequencies_per_band=16
    )
    deep = f"{z[1]:.0f}-{z[-1]:.0f} m"
    print(f"\nvs KRAKENC normal modes, {name}, {r[-1] / 1000:g} km, ranges > 2 km: mean |TL - modes| dB")
    print(f"{'band Hz':>8} | {'per-band 5 m':>12} {deep:>8} | {'multi-band 5 m':>14} {deep:>8}")
    for i, nominal in enumerate(bands.nominal_hz):
        cells = []
        for tl in (ref, multi):
            dev = np.abs(tl[i] - modes[i])[:, far]
            cells += [float(np.nanmean(dev[0])), float(np.nanmean(dev[1:]))]
        print(f"{nominal:8g} | {cells[0]:12.1f} {cells[1]:8.1f} | {cells[2]:14.1f} {cells[3]:8.1f}")


def beam_study(bands: BandSet, radials: dict[str, RadialEnvironment], beam_counts: tuple[int, ...]) -> None:
    """TL error vs beams and beam type (against 16000 Gaussian beams) and CPU cost, 100 m x 5 m receivers."""
    print("\nbeams vs accuracy, sectors: |TL - TL(16000 Gaussian beams)| dB over all bands and cells; CPU s")
    print(
        f"{'radial':>14} {'beams':>6} {'type':>5} {'CPU s':>6} | {'median':>6} {'p95':>5} {'mean':>6} ",
        end="",
    )
    print(f"{'mean >R/2':>9}")
    for name, env in radials.items():
        r = _ranges(env.max_range_m)
        far = r > 0.5 * r[-1]

        def run(
            n: int, kind: str, env: RadialEnvironment = env, r: NDArray[np.float64] = r
        ) -> NDArray[np.float64]:
            model = BellhopMultiBandModel(beams=n, beam_type=kind, step_m=50.0)
            return radial_band_tl(model, env, r, DEPTHS, bands=bands)

        _, _, ref = _timed(lambda: run(16000, "B"))
        for n in beam_counts:
            for kind in ("B", "G"):
                _, c, tl = _timed(partial(run, n, kind))
                med, p95, mean = _diff_stats(tl, ref)
                mean_far = _diff_stats(tl[..., far], ref[..., far])[2]
                row = f"{name:>14} {n:6d} {kind:>5} {c:6.2f} | {med:6.2f} {p95:5.2f} {mean:+6.2f}"
                print(f"{row} {mean_far:+9.2f}")


def step_and_grid_study(bands: BandSet, radials: dict[str, RadialEnvironment], beams: int) -> None:
    """Bellhop step size and receiver grid: CPU cost and change of TL."""
    print(f"\nstep size, sectors, {beams} Gaussian beams: change vs Bellhop's automatic step (depth/10)")
    print(f"{'radial':>14} {'step m':>7} {'CPU s':>6} | {'median':>6} {'p95':>5}")
    for name, env in radials.items():
        r = _ranges(env.max_range_m)

        def auto_step(env: RadialEnvironment = env, r: NDArray[np.float64] = r) -> NDArray[np.float64]:
            return radial_band_tl(BellhopMultiBandModel(beams=beams), env, r, DEPTHS, bands=bands)

        _, c0, base = _timed(auto_step)
        print(f"{name:>14} {'auto':>7} {c0:6.2f} |")
        for step in (50.0, 100.0, 200.0):
            model = BellhopMultiBandModel(beams=beams, step_m=step)
            _, c, tl = _timed(partial(radial_band_tl, model, env, r, DEPTHS, bands=bands))
            med, p95, _ = _diff_stats(tl, base)
            print(f"{name:>14} {step:7g} {c:6.2f} | {med:6.3f} {p95:5.3f}")
    env = sloping_ridge(50_000.0)
    print("receiver grid, 0-100 m, sloping 50 km radial, same model (CPU s):")
    for dr, dz in ((100.0, 5.0), (200.0, 5.0), (100.0, 10.0), (200.0, 10.0)):
        rr, zz = _ranges(env.max_range_m, dr), np.arange(0.0, 100.1, dz)
        model = BellhopMultiBandModel(beams=beams, step_m=50.0)
        _, c, _ = _timed(partial(radial_band_tl, model, env, rr, zz, bands=bands))
        print(f"  {dr:g} m x {dz:g} m ({rr.size} x {zz.size} receivers): {c:.2f}")


def precompute_cost(max_ranges_km: tuple[float, ...]) -> None:
    """Seconds per radial for the 30 bands with :func:`precompute_options`, sloping radials."""
    print(
        f"\nprecompute cost, 30 bands, precompute_options(R), receivers every {PRECOMPUTE_RANGE_STEP_M:g} m "
        f"x {PRECOMPUTE_DEPTH_STEP_M:g} m (0-100 m), sloping radials:"
    )
    for r_km in max_ranges_km:
        env = sloping_ridge(r_km * 1000.0)
        r = _ranges(env.max_range_m, PRECOMPUTE_RANGE_STEP_M)
        z = np.arange(0.0, 100.0 + 1e-9, PRECOMPUTE_DEPTH_STEP_M)
        options = precompute_options(env.max_range_m)
        model = BellhopMultiBandModel(**options)
        t, c, _ = _timed(partial(radial_band_tl, model, env, r, z), repeat=2)
        print(
            f"  {r_km:5g} km, {options}, {r.size} x {z.size} receivers: {t:.2f} s wall, "
            f"{c:.2f} s CPU per radial ({model.last_run_count} Bellhop runs)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 bands, one radial, short studies")
    args = parser.parse_args()
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs "
        f"(load average {os.getloadavg()[0]:.1f}); receivers {DEPTHS[0]:g}-{DEPTHS[-1]:g} m every 5 m"
    )
    if args.quick:
        bands = BandSet(index=STANDARD_BANDS.index[[4, 9, 16, 22, 28]])  # 31.5, 100, 500, 2000, 8000 Hz
        accuracy_and_speed("flat 200 m", flat_200(20_000.0), bands, decompose=True)
        beam_study(bands, {"sloping 20 km": sloping_ridge(20_000.0)}, (2000, 4000))
        precompute_cost((20.0,))
        return
    bands = STANDARD_BANDS
    accuracy_and_speed("flat 200 m", flat_200(), bands, decompose=True)
    accuracy_and_speed("sloping radial with a ridge", sloping_ridge(), bands, decompose=True)
    accuracy_and_speed("shallow 40 m", shallow_40(), bands, decompose=True)
    low_bands_vs_modes("flat 200 m", flat_200(30_000.0), BandSet(index=STANDARD_BANDS.index[:14:2]))
    # 40-1000 Hz: no trapped modes below ~30 Hz in 40 m of water.
    low_bands_vs_modes(
        "flat 40 m", shallow_40(), BandSet(index=STANDARD_BANDS.index[[5, 6, 8, 10, 12, 13, 15, 19]])
    )
    studies = {
        "sloping 50 km": sloping_ridge(50_000.0),
        "sloping 100 km": sloping_ridge(100_000.0),
        "shallow 30 km": shallow_40(30_000.0),
    }
    beam_study(bands, studies, (2000, 4000, 8000))
    step_and_grid_study(bands, {k: studies[k] for k in ("sloping 50 km", "shallow 30 km")}, 4000)
    precompute_cost((25.0, 50.0, 100.0))


if __name__ == "__main__":
    main()
