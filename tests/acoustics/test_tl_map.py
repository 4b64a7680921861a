"""``mute tl map``: the TL / received-level map (analytic field, and the surrogate over a tiny table)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mute_console.acoustics.bands import power_sum_db
from mute_console.acoustics.source_levels.jomopans_echo import band_levels_db
from mute_console.acoustics.source_levels.ship import Ship
from mute_console.acoustics.tl_field import AnalyticField
from mute_console.acoustics.tl_table.surrogate import surrogate_from_file
from mute_console.cli.main import main as cli_main
from mute_console.data.environment import Environment, load_environment
from mute_console.data.geo import utm_to_latlon
from mute_console.errors import MuteError
from mute_console.plots.tl_map import (
    STATUS_LAND,
    STATUS_NO_FIELD,
    STATUS_OUTSIDE,
    STATUS_SHALLOW,
    STATUS_VALID,
    band_position,
    compute_tl_map,
)
from mute_console.whales.depth import depth_over_seabed

SHIP = Ship(ship_class="other", speed_kn=12.7, length_m=208.8)
LAND_LL = ("49.2827", "-123.1207")  # downtown Vancouver
FAR_LL = ("48.62", "-123.25")  # Haro Strait, ~40 km from the small table's sources


@pytest.fixture(scope="module")
def env() -> Environment:
    return load_environment()


@pytest.fixture(scope="module")
def ship_ll(small_tl_table_path: Path) -> tuple[float, float]:
    """The small table's middle source (in Burrard Inlet), deg N / deg E."""
    surrogate = surrogate_from_file(small_tl_table_path)  # decodes and closes the file
    lat, lon = utm_to_latlon(*surrogate.source_xy[1])
    return float(lat), float(lon)


def _argv(ship_ll: tuple[float, float], out: Path, *extra: str) -> list[str]:
    lat, lon = ship_ll
    return [
        "tl",
        "map",
        "--source",
        f"{lat:.7f}",
        f"{lon:.7f}",
        "--radius-km",
        "3",
        "--out",
        str(out),
        *extra,
    ]


def test_analytic_map_values_and_masks(env: Environment, ship_ll: tuple[float, float]) -> None:
    field = AnalyticField()
    m = compute_tl_map(env, field, *ship_ll, 10.0, ship=SHIP, radius_m=3000.0, resolution_m=200.0)
    assert m.status.shape == (31, 31) and m.value_db.shape == (31, 31)
    X, Y = np.meshgrid(m.x_m, m.y_m)
    inside = np.hypot(X - m.source_xy[0], Y - m.source_xy[1]) <= 3000.0
    water = np.asarray(env.is_water_xy(X, Y))
    # land masked, water mapped (the analytic field has no "no field" cells), outside the disc not drawn
    assert np.array_equal(m.status == STATUS_LAND, inside & ~water)
    assert np.array_equal(m.status == STATUS_VALID, inside & water)
    assert np.all(m.status[~inside] == STATUS_OUTSIDE)
    assert (m.status == STATUS_LAND).sum() > 50 and (m.status == STATUS_VALID).sum() > 50
    assert np.all(np.isnan(m.value_db[m.status != STATUS_VALID]))
    # broadband RL of a valid cell = power sum of JE band SL - analytic TL at that receiver
    iy, ix = np.argwhere(m.status == STATUS_VALID)[7]
    z = float(m.receiver_depth_m[iy, ix])
    assert z == float(depth_over_seabed(10.0, m.seabed_depth_m[iy, ix]))
    tl = field.tl_db(m.source_xy, np.array([m.x_m[ix], m.y_m[iy]]), z)
    sl = band_levels_db("other", 12.7, 208.8, field.bands)
    assert m.value_db[iy, ix] == pytest.approx(float(power_sum_db(sl - tl)), abs=1e-6)
    assert m.source_level_db == pytest.approx(float(power_sum_db(sl)), abs=1e-6)
    # RL falls off with range from the ship
    r = np.hypot(X - m.source_xy[0], Y - m.source_xy[1])
    ok = m.status == STATUS_VALID
    assert np.corrcoef(r[ok], m.value_db[ok])[0, 1] < -0.5


def test_shallow_receivers_follow_the_whales_rule_or_are_masked(
    env: Environment, ship_ll: tuple[float, float]
) -> None:
    field = AnalyticField()
    on = compute_tl_map(env, field, *ship_ll, 40.0, band_hz=1000.0, radius_m=3000.0)
    valid = on.status == STATUS_VALID
    seabed = on.seabed_depth_m
    shallow = valid & (seabed < 41.0)  # less than 1 m of water below 40 m: the receiver moves up
    assert shallow.sum() > 10 and on.moved_receivers == int(shallow.sum())
    np.testing.assert_allclose(on.receiver_depth_m[shallow], np.maximum(seabed[shallow] - 1.0, 1.0))
    np.testing.assert_array_equal(on.receiver_depth_m[valid & ~shallow], 40.0)
    masked = compute_tl_map(env, field, *ship_ll, 40.0, band_hz=1000.0, radius_m=3000.0, below_seabed="mask")
    assert np.array_equal(masked.status == STATUS_SHALLOW, shallow)
    assert masked.moved_receivers == 0 and np.all(np.isnan(masked.value_db[shallow]))
    deep = valid & ~shallow
    np.testing.assert_array_equal(masked.value_db[deep], on.value_db[deep])
    assert on.quantity == "tl" and on.ship is None and on.units == "dB"


def test_surrogate_map_matches_the_field(
    env: Environment, small_tl_table_path: Path, ship_ll: tuple[float, float]
) -> None:
    surrogate = surrogate_from_file(small_tl_table_path)
    m = compute_tl_map(env, surrogate, *ship_ll, 5.0, band_hz=125.0, radius_m=3000.0)
    assert m.bands_hz.tolist() == [125.0] and m.table_source_xy is not None
    valid = np.argwhere(m.status == STATUS_VALID)
    assert valid.shape[0] > 20
    for iy, ix in valid[:: max(valid.shape[0] // 10, 1)]:
        z = float(m.receiver_depth_m[iy, ix])
        ref = surrogate.tl_db(m.source_xy, np.array([m.x_m[ix], m.y_m[iy]]), z)[0]
        assert m.value_db[iy, ix] == pytest.approx(float(ref), abs=1e-6)
    # cells where the table has no field (behind land along its radials) are never contoured
    assert np.all(np.isnan(m.value_db[m.status == STATUS_NO_FIELD]))


def test_console_noise_map_masks_no_field_cells(
    env: Environment, small_tl_table_path: Path, ship_ll: tuple[float, float]
) -> None:
    """The console overlay shares the map's rule: where the table has no path, no level (NaN)."""
    from mute_console.console.noise_map import BROADBAND, NoiseMap, level_range_db
    from mute_console.data.geo import latlon_to_utm
    from mute_console.sim.state import ShipState

    surrogate = surrogate_from_file(small_tl_table_path)
    x, y = (float(v) for v in latlon_to_utm(*ship_ll))
    sl = np.asarray(band_levels_db(SHIP.ship_class, SHIP.speed_kn, SHIP.length_m, surrogate.bands), float)
    ship = ShipState(
        t_s=0.0, x_m=x, y_m=y, lat=ship_ll[0], lon=ship_ll[1], heading_deg=0.0, speed_kn=SHIP.speed_kn,
        source_band_db=sl, source_level_db=float(power_sum_db(sl)),
    )  # fmt: skip
    raster = NoiseMap(env.grid, surrogate, half_width_m=3000.0, cell_m=250.0).received(ship, 5.0, BROADBAND)
    assert raster.no_field is not None and raster.no_field.any()
    assert np.all(np.isnan(raster.level_db[raster.no_field]))
    heard = np.isfinite(raster.level_db)
    assert heard.sum() > 20
    lo, _ = level_range_db(raster)
    # the colour range spans heard water only: never dragged down to source level - cap
    assert lo > float(power_sum_db(sl)) - surrogate.cap_db + 20.0
    m = compute_tl_map(env, surrogate, *ship_ll, 5.0, ship=SHIP, radius_m=3000.0, resolution_m=250.0)
    assert int(np.count_nonzero(m.status == STATUS_NO_FIELD)) > 0


@pytest.mark.parametrize("which", ["analytic", "table"])
def test_console_overlay_and_tl_map_give_the_same_numbers(
    env: Environment, small_tl_table_path: Path, ship_ll: tuple[float, float], which: str
) -> None:
    """One received-level grid behind both: same levels, same NaN cells, shallow water included."""
    from mute_console.console.noise_map import BROADBAND, NoiseMap
    from mute_console.data.geo import latlon_to_utm
    from mute_console.sim.state import ShipState

    field = AnalyticField() if which == "analytic" else surrogate_from_file(small_tl_table_path)
    cell, depth = 250.0, 20.0
    x, y = (round(float(v) / cell) * cell for v in latlon_to_utm(*ship_ll))  # on the overlay's cell grid
    lat, lon = (float(v) for v in utm_to_latlon(x, y))
    sl = np.asarray(band_levels_db(SHIP.ship_class, SHIP.speed_kn, SHIP.length_m, field.bands), float)
    ship = ShipState(
        t_s=0.0, x_m=x, y_m=y, lat=lat, lon=lon, heading_deg=0.0, speed_kn=SHIP.speed_kn,
        source_band_db=sl, source_level_db=float(power_sum_db(sl)),
    )  # fmt: skip
    for band, band_hz in ((BROADBAND, None), (band_position(field, 1000.0), 1000.0)):
        overlay = NoiseMap(env.grid, field, half_width_m=3000.0, cell_m=cell).received(ship, depth, band)
        m = compute_tl_map(
            env, field, lat, lon, depth, band_hz=band_hz, quantity="rl", ship=SHIP, radius_m=3000.0,
            resolution_m=cell,
        )  # fmt: skip
        np.testing.assert_allclose(overlay.x_m, m.x_m, atol=1e-6)
        np.testing.assert_allclose(overlay.y_m, m.y_m, atol=1e-6)
        # the map's receivers sit within 1e-9 m of the overlay's; leave out the cells whose centre is
        # on a bathymetry cell edge, where that is enough to change which grid cell they fall in
        g = env.grid
        fx = np.abs(((m.x_m - g.x[0]) / g.spacing_m) % 1.0 - 0.5) > 1e-6
        fy = np.abs(((m.y_m - g.y[0]) / g.spacing_m) % 1.0 - 0.5) > 1e-6
        compare = (m.status != STATUS_OUTSIDE) & fy[:, None] & fx[None, :]
        assert compare.sum() > 100 and int(np.count_nonzero(compare & (m.receiver_depth_m < depth))) > 10
        np.testing.assert_allclose(overlay.level_db[compare], m.value_db[compare], rtol=0, atol=1e-6)


def test_cli_png_and_json(
    tmp_path: Path, ship_ll: tuple[float, float], capsys: pytest.CaptureFixture[str]
) -> None:
    import matplotlib.image as mpimg

    out = tmp_path / "rl.png"
    assert cli_main([*_argv(ship_ll, out, "--depth", "10", "--tl", "analytic"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["out"] == str(out) and summary["band"] == "broadband" and summary["quantity"] == "rl"
    assert summary["units"] == "dB re 1 uPa" and summary["tl_model"] == "analytic"
    assert summary["depth_m"] == 10.0 and len(summary["bands_hz"]) == 30
    assert summary["source"]["lat"] == pytest.approx(ship_ll[0])
    grid = summary["grid"]
    assert (grid["nx"], grid["ny"], grid["resolution_m"], grid["radius_km"]) == (31, 31, 200.0, 3.0)
    assert sum(grid["cells"].values()) == 31 * 31 and grid["cells"]["land"] > 0
    st = summary["stats_db"]
    chain = [st["min"], st["p5"], st["p25"], st["p50"], st["p75"], st["p95"], st["max"]]
    assert chain == sorted(chain) and 80 < st["p50"] < 180
    assert out.stat().st_size > 20_000
    img = mpimg.imread(out)
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert np.unique(img[..., :3].reshape(-1, 3), axis=0).shape[0] > 100  # a real picture, not blank
    # the text output names the file
    assert (
        cli_main(_argv(ship_ll, tmp_path / "tl.png", "--depth", "10", "--tl", "analytic", "--band", "1000"))
        == 0
    )
    text = capsys.readouterr().out
    assert "wrote" in text and "1000 Hz band TL" in text and (tmp_path / "tl.png").is_file()


def test_cli_bellhop_table(
    tmp_path: Path,
    small_tl_table_path: Path,
    ship_ll: tuple[float, float],
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "tl.png"
    argv = _argv(ship_ll, out, "--depth", "20", "--band", "1000", "--quantity", "rl")
    assert cli_main([*argv, "--tl", "bellhop", "--tl-table", str(small_tl_table_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tl_model"] == f"bellhop-gridded ({small_tl_table_path.name})"
    assert summary["band"] == 1000.0 and summary["bands_hz"] == [1000.0]
    assert summary["quantity"] == "rl" and summary["source_level_db"] > 150
    assert summary["grid"]["cells"]["valid"] > 20 and out.stat().st_size > 20_000


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--source", *LAND_LL], "on land"),
        (["--band", "1100"], "no 1100 Hz band"),
        (["--band", "loud"], "--band must be"),
        (["--depth", "-5"], "argument --depth: must be >= 0"),
        (["--speed-kn", "0"], "--speed-kn"),
        (["--tl", "bellhop", "--source", *FAR_LL], "off the TL table"),
    ],
)
def test_cli_errors_one_line_exit_2(
    extra: list[str],
    words: str,
    tmp_path: Path,
    small_tl_table_path: Path,
    ship_ll: tuple[float, float],
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "x.png"
    argv = [*_argv(ship_ll, out, "--depth", "10", "--tl-table", str(small_tl_table_path)), *extra]
    if "--tl" not in extra:
        argv += ["--tl", "analytic"]
    assert cli_main([*argv, "--json"]) == 2  # the later --source / --depth win
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], captured.err
    assert not out.exists()


def test_library_errors(env: Environment, ship_ll: tuple[float, float]) -> None:
    field = AnalyticField()
    with pytest.raises(MuteError, match="needs a ship"):
        compute_tl_map(env, field, *ship_ll, 10.0)
    with pytest.raises(MuteError, match="too large"):
        compute_tl_map(env, field, *ship_ll, 10.0, band_hz=100.0, radius_m=100_000.0, resolution_m=20.0)
    with pytest.raises(MuteError, match="unknown quantity"):
        compute_tl_map(env, field, *ship_ll, 10.0, band_hz=100.0, quantity="spl")


def test_cli_source_model(
    tmp_path: Path, ship_ll: tuple[float, float], capsys: pytest.CaptureFixture[str]
) -> None:
    levels = {}
    for model in ("jomopans-echo", "ross"):
        out = tmp_path / f"{model}.png"
        argv = [*_argv(ship_ll, out, "--depth", "10", "--tl", "analytic"), "--source-model", model, "--json"]
        assert cli_main(argv) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["ship"]["source_model"] == model
        levels[model] = summary["source_level_db"]
    assert levels["ross"] != levels["jomopans-echo"]
    assert cli_main([*_argv(ship_ll, tmp_path / "x.png", "--depth", "10"), "--source-model", "randi"]) == 2
    assert "--source-model" in capsys.readouterr().err
