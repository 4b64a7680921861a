"""Merged bathymetry grid: known points, queries, land mask vs GSHHG, cache."""

from __future__ import annotations

import numpy as np

from mute_console.data.bathymetry import DEFAULT_GRID, GridSettings, grid_cache_path, load_grid
from mute_console.data.environment import Environment
from mute_console.data.geo import lonlat_to_utm

HARO = (48.55, -123.20)
SAN_JUAN_ISLAND = (48.53, -123.08)


def test_grid_is_regular_utm_at_200_m_covering_the_route(env: Environment) -> None:
    g = env.grid
    assert g.crs == "EPSG:32610"
    assert g.spacing_m == 200.0
    np.testing.assert_allclose(np.diff(g.x), 200.0)
    np.testing.assert_allclose(np.diff(g.y), 200.0)
    lon0, lon1, lat0, lat1 = g.extent_ll
    assert lon0 <= -125.2 and lon1 >= -122.2 and lat0 <= 48.0 and lat1 >= 49.5
    assert g.depth.shape == g.land.shape == (g.y.size, g.x.size)


def test_haro_strait_is_deep_water(env: Environment) -> None:
    assert bool(env.is_water_ll(*HARO))
    assert float(env.depth_ll(*HARO)) > 100.0


def test_san_juan_island_is_land(env: Environment) -> None:
    assert not bool(env.is_water_ll(*SAN_JUAN_ISLAND))
    assert bool(env.coastline.is_land_ll(*SAN_JUAN_ISLAND))


def test_queries_are_vectorised_in_latlon_and_utm(env: Environment) -> None:
    lat = np.array([[HARO[0], SAN_JUAN_ISLAND[0]], [48.646343, 47.0]])
    lon = np.array([[HARO[1], SAN_JUAN_ISLAND[1]], [-123.313054, -126.0]])
    d = env.depth_ll(lat, lon)
    w = env.is_water_ll(lat, lon)
    assert d.shape == w.shape == (2, 2)
    assert w.tolist() == [[True, False], [True, False]]
    assert np.isnan(d[1, 1])  # off the grid
    x, y = lonlat_to_utm(lon, lat)
    np.testing.assert_array_equal(env.is_water_xy(x, y), w)
    np.testing.assert_allclose(env.depth_xy(x, y), d, equal_nan=True)


def test_bilinear_depth_matches_cell_values_at_centres(env: Environment) -> None:
    g = env.grid
    rng = np.random.default_rng(0)
    iy = rng.integers(1, g.y.size - 1, 200)
    ix = rng.integers(1, g.x.size - 1, 200)
    np.testing.assert_allclose(g.depth_xy(g.x[ix], g.y[iy]), g.depth[iy, ix], rtol=1e-6, atol=1e-4)
    # halfway between two cells the depth is their mean
    mid = g.depth_xy(g.x[ix] + 100.0, g.y[iy])
    np.testing.assert_allclose(mid, 0.5 * (g.depth[iy, ix] + g.depth[iy, ix + 1]), rtol=1e-6, atol=1e-4)


def test_navigable_needs_draft_plus_clearance(env: Environment) -> None:
    assert bool(env.navigable_ll(*HARO, draft_m=11.0, under_keel_clearance_m=2.0))
    assert not bool(env.navigable_ll(*HARO, draft_m=11.0, under_keel_clearance_m=1000.0))
    assert not bool(env.navigable_ll(*SAN_JUAN_ISLAND, draft_m=0.1))
    mask = env.grid.navigable_mask(11.0, 2.0)
    assert mask.sum() < (~env.grid.land).sum()


def test_sea_cells_have_positive_depths_and_land_is_zero(env: Environment) -> None:
    g = env.grid
    sea = ~g.land
    assert g.depth[sea].min() >= DEFAULT_GRID.min_depth_m
    assert 300.0 < g.depth[sea].max() < 500.0
    assert np.all(g.depth[g.land] == 0.0)
    assert set(np.unique(g.source[sea])) <= {1, 2, 3, 4}


def test_land_mask_agrees_with_gshhg(env: Environment) -> None:
    g = env.grid
    rng = np.random.default_rng(1)
    iy = rng.integers(0, g.y.size, 4000)
    ix = rng.integers(0, g.x.size, 4000)
    gshhg_land = env.coastline.is_land_xy(g.x[ix], g.y[iy])
    grid_land = g.land[iy, ix]
    assert np.all(grid_land[gshhg_land])  # GSHHG land is always land on the grid
    assert np.mean(grid_land == gshhg_land) > 0.97


def test_cached_grid_is_used(env: Environment) -> None:
    again = load_grid(env.settings.grid)
    assert again.loaded_from_cache
    assert again.cache_path == env.grid.cache_path == grid_cache_path(env.settings.grid)
    np.testing.assert_array_equal(again.depth, env.grid.depth)
    # another spacing is another cache entry
    assert grid_cache_path(GridSettings(spacing_m=150.0)) != grid_cache_path(DEFAULT_GRID)


def test_radial_depth_profile(env: Environment) -> None:
    x0, y0 = lonlat_to_utm(HARO[1], HARO[0])
    r = np.linspace(0.0, 5000.0, 51)
    prof = env.grid.depth_along_radial(float(x0), float(y0), 90.0, r)  # towards San Juan Island
    assert prof.shape == r.shape
    assert prof[0] > 100.0 and prof[-1] == 0.0


def test_sea_at_least_is_the_two_queries_in_one(env: Environment) -> None:
    """``sea_at_least`` = sea cell and bilinear depth >= the limit, on and off the grid, at NaN too."""
    g = env.grid
    rng = np.random.default_rng(3)
    x0, x1, y0, y1 = g.extent_xy
    x = rng.uniform(x0 - 500.0, x1 + 500.0, 20_000)
    y = rng.uniform(y0 - 500.0, y1 + 500.0, 20_000)
    x[:5] = np.nan
    x[5:9], y[5:9] = g.x[[0, -1, 3, 7]], g.y[[0, -1, 9, 2]]  # cell centres, grid corners
    for limit in (0.0, 5.0, 40.0):
        expected = g.is_water_xy(x, y) & (np.nan_to_num(g.depth_xy(x, y), nan=-1.0) >= limit)
        np.testing.assert_array_equal(g.sea_at_least(x, y, limit), expected)
    assert g.sea_at_least(x.reshape(100, 200), y.reshape(100, 200), 5.0).shape == (100, 200)
