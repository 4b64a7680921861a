"""TL table precompute: direct-run equality, resume after a kill, retries, Dask, staleness, atomic parts.

Tiny tables throughout (a few sources, bands and radials, a few km). The
analytic spreading model stands in where Bellhop is not the point; the first
test runs the real ``bellhop.exe``. Test-only models registered here
(``tltest-*``) fail, flake or sleep on purpose.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import shapely
import xarray as xr
from numpy.typing import NDArray

from mute_console.acoustics.bands import BandSet
from mute_console.acoustics.propagation import (
    PropagationError,
    RadialEnvironment,
    available_models,
    band_transmission_loss,
    get_model,
    register_function_model,
)
from mute_console.acoustics.tl_table import (
    DEFAULT_TL_SETTINGS,
    StaleTableWarning,
    TLTableSettings,
    dequantise_tl,
    load_tl_table,
    parts_dir_for,
    precompute,
    quantise_tl,
)
from mute_console.acoustics.tl_table.geometry import source_positions
from mute_console.acoustics.tl_table.records import (
    RADIAL_FAILED,
    RADIAL_NO_WATER,
    RADIAL_RETRIED,
    SOURCE_FAILED,
    SOURCE_OK,
    SOURCE_RETRIED,
    SourceResult,
)
from mute_console.acoustics.tl_table.store import atomic_path, read_part, valid_part, write_part
from mute_console.cli.main import main as cli_main
from mute_console.data.environment import Environment, load_environment
from mute_console.errors import MuteError
from mute_console.paths import data_dir

TINY = TLTableSettings(
    spacing_km=15.0,
    max_sources=4,
    bands_hz=(125.0, 1000.0),
    n_radials=4,
    radius_km=3.0,
    range_max_step_m=250.0,
    depths_m=(5.0, 20.0, 50.0),
    model="analytic",
)

# ------------------------------------------------------------ test-only models
_CALLS: dict[str, int] = {}
_FAIL_AT_SOURCE_DEPTH: list[float] = []


def _analytic(env: RadialEnvironment, f: NDArray, r: NDArray, z: NDArray, **kw: object) -> NDArray:
    return get_model("analytic").transmission_loss(env, f, r, z, volume_absorption=False)


def _always_fails_at_one_source(env: RadialEnvironment, f: NDArray, r: NDArray, z: NDArray, **kw: object):
    if _FAIL_AT_SOURCE_DEPTH and abs(env.depth_m[0] - _FAIL_AT_SOURCE_DEPTH[0]) < 1e-9:
        _CALLS["fail"] = _CALLS.get("fail", 0) + 1
        raise PropagationError("Bellhop failed (exit code 2) on f000.env", "FATAL ERROR: test-injected")
    return _analytic(env, f, r, z)


def _fails_first_time(env: RadialEnvironment, f: NDArray, r: NDArray, z: NDArray, **kw: object):
    key = f"flaky-{env.depth_m[0]:.6f}-{env.max_range_m:.3f}-{env.depth_m.sum():.6f}"
    _CALLS[key] = _CALLS.get(key, 0) + 1
    if _CALLS[key] == 1:
        raise PropagationError("transient failure", "")
    return _analytic(env, f, r, z)


def _slow(env: RadialEnvironment, f: NDArray, r: NDArray, z: NDArray, **kw: object) -> NDArray:
    time.sleep(0.04)
    return _analytic(env, f, r, z)


for _name, _fn in (
    ("tltest-fail", _always_fails_at_one_source),
    ("tltest-flaky", _fails_first_time),
    ("tltest-slow", _slow),
):
    if _name not in available_models():
        register_function_model(_name, _fn)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def env() -> Environment:
    return load_environment()


def _data(path: Path) -> dict[str, NDArray]:
    """The arrays of a table that must be identical between equivalent runs."""
    t = load_tl_table(path)
    return {
        "tl": t.tl_codes(),
        "status": t.source_status,
        "radial_status": t.radial_status,
        "xy": t.source_xy,
        "bottom": t.bottom_depth_m,
        "hash": np.array(t.content_hash),
    }


def _assert_same_table(a: Path, b: Path) -> None:
    da, db = _data(a), _data(b)
    for key in da:
        np.testing.assert_array_equal(da[key], db[key], err_msg=key)


# ---------------------------------------------------------------------- tests
def test_settings_json_roundtrip_hash_and_validation() -> None:
    s = TINY.with_changes(model_options=(("beams", 300), ("max_angle_deg", 70.0)), offsets_km=(1.5, 0, -1.5))
    back = TLTableSettings.from_json(s.to_json())
    assert back == s and back.digest() == s.digest()
    assert s.offsets_km == (-1.5, 0.0, 1.5)
    assert s.digest() != TINY.digest()
    r = TINY.ranges_m()
    assert r[0] == TINY.range_min_m and r[-1] == 3000.0 and np.all(np.diff(r) > 0)
    assert np.diff(r).max() <= TINY.range_max_step_m + 1e-9
    assert DEFAULT_TL_SETTINGS.model in available_models()  # the shipped table's model exists
    assert len(DEFAULT_TL_SETTINGS.bands) == 30 and DEFAULT_TL_SETTINGS.radius_km == 100.0
    with pytest.raises(MuteError, match="nominal decidecade"):
        TLTableSettings(bands_hz=(123.0,))
    with pytest.raises(MuteError, match="receiver depths"):
        TLTableSettings(depths_m=(10.0, 5.0))


def test_quantise_roundtrip_nan_inf() -> None:
    tl = np.array([np.nan, np.inf, 0.004, 63.456, 200.0, 1e6])
    back = dequantise_tl(quantise_tl(tl, 0.01), 0.01)
    assert np.isnan(back[0]) and np.isposinf(back[1])
    np.testing.assert_allclose(back[2:5], [0.0, 63.46, 200.0], atol=1e-4)
    assert back[5] == pytest.approx(327.66, abs=1e-3)  # clipped below the +inf code


@pytest.mark.parametrize("model_name", ["bellhop", "bellhop-multiband"])
def test_bellhop_radial_equals_direct_run(tmp_path: Path, env: Environment, model_name: str) -> None:
    """Real Bellhop: a radial of the table = band_transmission_loss on the same radial built here."""
    s = TINY.with_changes(
        model=model_name, model_options=(("beams", 200),), max_sources=2, n_radials=3, tl_quantum_db=0.01
    )
    out = tmp_path / "tl.nc"
    rep = precompute(s, out, workers=1, progress=False)
    assert rep.assembled and rep.n_computed == 2 and rep.n_failed == 0
    table = load_tl_table(out)
    cl = env.centreline
    x0, y0 = (float(v) for v in cl.point_at(0.0))
    np.testing.assert_allclose(table.source_xy[0], [x0, y0], atol=1e-6)
    assert table.sources["along_track_m"][1] == pytest.approx(15_000.0)
    bands = BandSet(index=table.bands.index)
    np.testing.assert_allclose(table.bands.nominal_hz, [125.0, 1000.0])
    np.testing.assert_allclose(
        table.bands.centre_hz, [1000 * 10 ** (-9 / 10), 1000.0], rtol=1e-12
    )  # exact centres
    ranges = s.ranges_m()
    depths = np.array(s.depths_m)
    tl = table.tl_db(0)
    compared = 0
    for j, bearing in enumerate(table.bearings_deg):
        # independent construction of the radial: grid samples cut at the first land sample
        r = np.unique(np.concatenate([np.arange(0.0, 3000.0 + 1e-6, s.bathymetry_step_m), ranges]))
        d = env.grid.depth_along_radial(x0, y0, bearing, r)
        b = np.radians(bearing)
        wet = env.is_water_xy(x0 + r * np.sin(b), y0 + r * np.cos(b)) & (np.nan_to_num(d) > 0)
        n = int(np.argmin(wet)) if not wet.all() else r.size
        if n < 2:
            assert table.radial_status[0, j] == RADIAL_NO_WATER and np.isnan(tl[j]).all()
            continue
        radial = RadialEnvironment(r[:n], d[:n], env.ssp.depth_m, env.ssp.speed_m_s, source_depth_m=6.0)
        direct = band_transmission_loss(get_model(model_name, beams=200), radial, bands, ranges, depths)
        assert table.radial_end_m[0, j] == pytest.approx(r[n - 1], abs=1e-3)
        np.testing.assert_array_equal(np.isnan(tl[j]), np.isnan(direct))
        ok = np.isfinite(direct)
        assert ok.sum() > 10
        np.testing.assert_allclose(tl[j][ok], direct[ok], atol=0.0051)  # storage quantum 0.01 dB
        compared += 1
    assert compared >= 2
    # metadata
    a = table.attrs
    assert a["model"] == model_name and json.loads(a["model_options_json"]) == {"beams": 200}
    prov = table.provenance
    assert set(prov["data_files"]) >= {"ssp/ssp_profiles.csv", "bathymetry/bathymetry_202108.nc"}
    assert all(len(v["sha256"]) == 64 for v in prov["data_files"].values())
    assert json.loads(a["machine_json"])["cpu_count"] >= 1 and float(a["elapsed_s"]) > 0
    assert json.loads(a["provenance_info_json"])["grid_key"] == env.grid_key
    assert not table.stale and not table.code_changed
    # a plain CF reader (xarray) decodes the same numbers: NaN for no water, scale_factor applied
    with xr.open_dataset(out) as ds:
        decoded = ds["tl"].values[0]
        assert ds["band_nominal_hz"].values.tolist() == [125.0, 1000.0]
    finite = np.isfinite(tl)
    np.testing.assert_array_equal(np.isnan(decoded), np.isnan(tl))
    np.testing.assert_allclose(decoded[finite], tl[finite], atol=1e-4)


def test_resume_after_partial_run_skips_done_sources(tmp_path: Path) -> None:
    ref = tmp_path / "ref.nc"
    precompute(TINY, ref, workers=1, progress=False)
    out = tmp_path / "tl.nc"
    first = precompute(TINY, out, workers=1, progress=False, stop_after=2)
    assert not first.assembled and first.n_computed == 2 and not out.exists()
    parts = sorted(parts_dir_for(out).glob("src_*.nc"))
    assert len(parts) == 2
    stamps = {p.name: p.stat().st_mtime_ns for p in parts}
    second = precompute(TINY, out, workers=1, progress=False, keep_parts=True)
    assert second.n_done_before == 2 and second.n_computed == TINY.max_sources - 2 and second.assembled
    for name, stamp in stamps.items():
        assert (parts_dir_for(out) / name).stat().st_mtime_ns == stamp  # not rewritten
    _assert_same_table(out, ref)
    third = precompute(TINY, out, workers=1, progress=False)
    assert third.up_to_date and third.n_computed == 0


_KILL_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from mute_console.acoustics.propagation import get_model, register_function_model
    from mute_console.acoustics.tl_table import TLTableSettings, precompute

    def slow(env, f, r, z, **kw):
        time.sleep(0.04)
        return get_model("analytic").transmission_loss(env, f, r, z, volume_absorption=False)

    register_function_model("tltest-slow", slow)
    settings = TLTableSettings.from_json(sys.argv[2])
    precompute(settings, sys.argv[1], workers=1, progress=False)
    """
)


def test_resume_after_kill_minus_9(tmp_path: Path) -> None:
    """A precompute killed by SIGKILL resumes to the same table, computing only the missing sources."""
    s = TINY.with_changes(model="tltest-slow", max_sources=8, n_radials=6)
    out = tmp_path / "tl.nc"
    script = tmp_path / "run.py"
    script.write_text(_KILL_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(out), s.to_json()])
    parts = parts_dir_for(out)
    deadline = time.monotonic() + 60
    try:
        while len(list(parts.glob("src_*.nc"))) < 2:
            assert proc.poll() is None, "the precompute finished before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.005)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    visible = sorted(parts.glob("src_*.nc"))
    assert 2 <= len(visible) < 8 and not out.exists()
    for p in visible:  # every visible part is complete and readable
        assert read_part(p).tl.shape == (6, 2, 3, s.ranges_m().size)
    resumed = precompute(s, out, workers=1, progress=False)
    assert resumed.n_done_before == len(visible) and resumed.n_computed == 8 - len(visible)
    assert resumed.assembled and not parts.exists()
    ref = tmp_path / "ref.nc"
    precompute(s, ref, workers=1, progress=False)
    _assert_same_table(out, ref)


def test_failing_source_is_retried_once_and_recorded(tmp_path: Path, env: Environment) -> None:
    s = TINY.with_changes(model="tltest-fail", max_sources=3)
    target = 1
    _FAIL_AT_SOURCE_DEPTH[:] = [source_positions(env, s)[target].water_depth_m]
    _CALLS.pop("fail", None)
    out = tmp_path / "tl.nc"
    rep = precompute(s, out, workers=1, progress=False)
    assert rep.assembled and rep.n_failed == 1 and rep.failed[0]["index"] == target
    table = load_tl_table(out)
    wet = table.radial_status[target] != RADIAL_NO_WATER
    assert _CALLS["fail"] == 2 * int(wet.sum())  # each radial: one try + one retry
    assert table.source_status.tolist() == [SOURCE_OK, SOURCE_FAILED, SOURCE_OK]
    assert np.all(table.radial_status[target][wet] == RADIAL_FAILED)
    assert (
        "test-injected" in table.source_message[target] and "PropagationError" in table.source_message[target]
    )
    assert np.isnan(table.tl_db(target)).all() and np.isfinite(table.tl_db(0)).any()
    assert not table.ok[target] and table.ok[0]
    assert parts_dir_for(out).is_dir()  # kept: a failed source can be retried
    # a rerun keeps the recorded failure; --retry-failed recomputes just that source
    assert precompute(s, out, workers=1, progress=False).up_to_date
    _FAIL_AT_SOURCE_DEPTH.clear()
    again = precompute(s, out, workers=1, progress=False, retry_failed=True)
    assert again.n_computed == 1 and again.n_failed == 0
    assert load_tl_table(out).source_status.tolist() == [SOURCE_OK] * 3


def test_transient_failure_recovers_on_retry(tmp_path: Path) -> None:
    s = TINY.with_changes(model="tltest-flaky", max_sources=2)
    rep = precompute(s, tmp_path / "flaky.nc", workers=1, progress=False)
    precompute(TINY.with_changes(max_sources=2), tmp_path / "ref.nc", workers=1, progress=False)
    flaky, ref = load_tl_table(tmp_path / "flaky.nc"), load_tl_table(tmp_path / "ref.nc")
    assert rep.n_retried == 2 and rep.n_failed == 0
    assert flaky.source_status.tolist() == [SOURCE_RETRIED] * 2
    assert set(flaky.radial_status.ravel()) <= {RADIAL_RETRIED, RADIAL_NO_WATER}
    np.testing.assert_array_equal(flaky.tl_codes(), ref.tl_codes())


def test_dask_local_cluster_matches_process_pool(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    s = TINY.with_changes(max_sources=3)
    pool_out = tmp_path / "pool.nc"
    rep_pool = precompute(s, pool_out, workers=2, progress=False)
    assert rep_pool.backend == "processes:2" and rep_pool.assembled
    with (
        LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        rep_dask = precompute(s, tmp_path / "dask.nc", scheduler=client, progress=False)
    assert rep_dask.backend.startswith("dask:") and rep_dask.assembled and rep_dask.n_computed == 3
    _assert_same_table(pool_out, tmp_path / "dask.nc")


def test_stale_detection(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "tl.nc"
    precompute(TINY.with_changes(max_sources=2), out, workers=1, progress=False)
    assert not load_tl_table(out).stale
    other = TINY.with_changes(max_sources=2, n_radials=8)
    with pytest.raises(MuteError, match=r"stale: settings differ.*n_radials.*mute tl precompute") as err:
        load_tl_table(out, expected=other)
    assert "\n" not in str(err.value)
    with pytest.warns(StaleTableWarning):
        assert load_tl_table(out, expected=other, on_stale="warn").stale
    # a copy of the data folder (new mtimes, same content) is not a change ...
    copy = tmp_path / "data"
    shutil.copytree(data_dir(), copy)
    monkeypatch.setenv("MUTE_DATA_DIR", str(copy))
    time.sleep(0.01)
    (copy / "ssp" / "ssp_profiles.csv").touch()
    assert not load_tl_table(out).stale
    # ... a changed input file is
    csv = copy / "ssp" / "ssp_profiles.csv"
    csv.chmod(0o644)
    csv.write_text(csv.read_text() + "\n")
    with pytest.raises(MuteError, match=r"stale: inputs changed \(data_files\.ssp/ssp_profiles\.csv"):
        load_tl_table(out)
    assert load_tl_table(out, on_stale="ignore").stale
    with pytest.raises(MuteError, match="no TL table"):
        load_tl_table(tmp_path / "missing.nc")


def test_atomic_part_writes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    parts = tmp_path / "x.nc.parts"
    parts.mkdir()
    result = SourceResult(
        index=0,
        content_hash="abc",
        tl=np.zeros((2, 1, 3, 4), np.int16),
        radial_status=np.zeros(2, np.int8),
        status=SOURCE_OK,
        message="",
        compute_s=0.1,
        worker="w",
    )

    def interrupted(src: object, dst: object) -> None:
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(os, "replace", interrupted)
        with pytest.raises(KeyboardInterrupt):
            write_part(parts, result)
    assert list(parts.iterdir()) == []  # neither the part nor its temporary is left
    with pytest.raises(RuntimeError), atomic_path(parts / "y.nc") as tmp:
        tmp.write_bytes(b"half a file")
        raise RuntimeError("writer died")
    assert list(parts.iterdir()) == []
    path = write_part(parts, result)
    assert valid_part(path, 0, "abc") is not None and valid_part(path, 0, "other") is None
    assert [p.name for p in parts.iterdir()] == ["src_00000.nc"]

    # leftovers of a killed run: a hidden temporary (removed) and an unreadable part (recomputed)
    s = TINY.with_changes(max_sources=2)
    out = tmp_path / "tl.nc"
    precompute(s, out, workers=1, progress=False, stop_after=1)
    p = parts_dir_for(out)
    (p / ".src_00001.999.partial.nc").write_bytes(b"partial")
    done = next(p.glob("src_*.nc"))
    other = p / ("src_00000.nc" if done.name == "src_00001.nc" else "src_00001.nc")
    other.write_bytes(b"not netcdf")
    rep = precompute(s, out, workers=1, progress=False, keep_parts=True)
    assert rep.n_done_before == 1 and rep.n_computed == 1 and rep.assembled
    assert not list(p.glob(".*partial*"))


def test_cli_precompute_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli.nc"
    args = ["tl", "precompute", "--model", "analytic", "--limit-sources", "2", "--radials", "4"]
    args += ["--radius-km", "2", "--bands", "100", "1000", "--offsets-km", "0", "-1.5"]
    args += ["--workers", "1", "--no-progress", "--out", str(out), "--json"]
    assert cli_main(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["assembled"] and report["n_sources"] == 2 and report["n_failed"] == 0
    table = load_tl_table(out)
    assert table.settings.bands_hz == (100.0, 1000.0) and table.settings.offsets_km == (-1.5, 0.0)
    assert set(table.sources["offset_m"]) <= {0.0, -1500.0}
    assert np.all(np.diff(table.sources["along_track_m"]) >= 0)
    env = load_environment()
    for x, y, off in zip(table.sources["x_m"], table.sources["y_m"], table.sources["offset_m"], strict=True):
        if off:  # offset sources only where inside the corridor, in water
            assert shapely.contains_xy(env.corridor, x, y) and env.is_water_xy(x, y)
    assert cli_main(["tl", "precompute", "--bands", "123", "--out", str(out)]) == 2


def test_a_hybrid_table_reuses_the_ray_bands_of_a_bellhop_table(tmp_path: Path) -> None:
    """``reuse_from``: the ray bands are copied, the low bands computed; the result equals a full run."""
    rays = TINY.with_changes(
        model="bellhop-multiband", model_options=(("beams", 200), ("method", "arrivals")), mode="image",
        bands_hz=(50.0, 125.0, 1000.0), max_sources=2, n_radials=3,
    )  # fmt: skip
    hybrid = rays.with_changes(
        model="modes-bellhop",
        model_options=(*rays.model_options, ("crossover_hz", 100.0), ("modes_frequencies_per_band", 3)),
    )
    lender = tmp_path / "rays.nc"
    precompute(rays, lender, workers=1, progress=False)
    reused = precompute(hybrid, tmp_path / "reused.nc", workers=1, progress=False, reuse_from=lender)
    full = precompute(hybrid, tmp_path / "full.nc", workers=1, progress=False)
    assert reused.assembled and full.assembled and reused.content_hash == full.content_hash
    a, b, c = (load_tl_table(p) for p in (tmp_path / "reused.nc", tmp_path / "full.nc", lender))
    np.testing.assert_array_equal(a.tl_codes(), b.tl_codes())
    np.testing.assert_array_equal(a.tl_codes()[:, :, 1:], c.tl_codes()[:, :, 1:])  # 125 Hz, 1 kHz copied
    assert not np.array_equal(a.tl_codes()[:, :, 0], c.tl_codes()[:, :, 0])  # 50 Hz from the modes
    run = json.loads(a.attrs["run_json"])
    assert run["reused_bands"]["bands_hz"] == [125.0, 1000.0]
    assert run["reused_bands"]["from_content_hash"] == c.content_hash
    # a lender computed with other settings is refused, naming the difference
    other = rays.with_changes(n_radials=4)
    precompute(other, tmp_path / "other.nc", workers=1, progress=False)
    with pytest.raises(MuteError, match="n_radials"):
        precompute(hybrid, tmp_path / "x.nc", workers=1, progress=False, reuse_from=tmp_path / "other.nc")
    with pytest.raises(MuteError, match="modes-bellhop"):
        precompute(rays, tmp_path / "y.nc", workers=1, progress=False, reuse_from=lender)


def test_cli_reuse_bands_from_a_missing_or_unfit_table_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = ["tl", "precompute", "--limit-sources", "1", "--radials", "2", "--radius-km", "2"]
    base += ["--bands", "50", "125", "--workers", "1", "--no-progress", "--out", str(tmp_path / "t.nc")]
    assert cli_main([*base, "--reuse-bands-from", str(tmp_path / "missing.nc")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.nc" in err[0] and "Traceback" not in err[0]
    other = tmp_path / "analytic.nc"  # a table of another model lends nothing
    assert cli_main(["tl", "precompute", "--model", "analytic", *base[2:-1], str(other)]) == 0
    capsys.readouterr()
    assert cli_main([*base, "--reuse-bands-from", str(other)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot lend its bands" in err[0]
    assert not (tmp_path / "t.nc").exists()
