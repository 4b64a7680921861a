"""CRS helpers: WGS84 <-> UTM 10N, unit constants."""

from __future__ import annotations

import numpy as np

from mute_console.data.geo import (
    KNOT_M_S,
    METRES_PER_NM,
    dm_to_deg,
    latlon_to_utm,
    lonlat_to_utm,
    m_to_nm,
    nm_to_m,
    utm_to_latlon,
    utm_to_lonlat,
)


def test_round_trip_is_vectorised_and_exact() -> None:
    lat = np.array([[48.0, 48.5], [49.0, 49.5]])
    lon = np.array([[-125.2, -124.0], [-123.0, -122.2]])
    x, y = lonlat_to_utm(lon, lat)
    assert x.shape == lat.shape
    lon2, lat2 = utm_to_lonlat(x, y)
    np.testing.assert_allclose(lon2, lon, atol=1e-9)
    np.testing.assert_allclose(lat2, lat, atol=1e-9)
    la3, lo3 = utm_to_latlon(*latlon_to_utm(lat, lon))
    np.testing.assert_allclose(la3, lat, atol=1e-9)
    np.testing.assert_allclose(lo3, lon, atol=1e-9)


def test_central_meridian_and_units() -> None:
    x, _ = lonlat_to_utm(-123.0, 48.5)
    assert abs(float(x) - 500_000.0) < 1e-6  # zone 10 central meridian, false easting
    assert METRES_PER_NM == 1852.0
    assert abs(KNOT_M_S - 0.514444) < 1e-6
    assert nm_to_m(1.0) == 1852.0
    assert m_to_nm(3704.0) == 2.0
    assert dm_to_deg(123, 30.0, "W") == -123.5


def test_polyline_lengths() -> None:
    from mute_console.data.geo import cumulative_length_m, polyline_length_m, segment_lengths_m

    xy = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [3.0, 10.0]])
    np.testing.assert_array_equal(segment_lengths_m(xy), [5.0, 0.0, 6.0])
    np.testing.assert_array_equal(cumulative_length_m(xy), [0.0, 5.0, 5.0, 11.0])
    assert polyline_length_m(xy) == 11.0 and polyline_length_m(xy[:1]) == 0.0
    rng = np.random.default_rng(0)
    track = np.cumsum(rng.normal(0.0, 500.0, (200, 2)), axis=0)
    assert polyline_length_m(track) == float(np.sum(np.hypot(*np.diff(track, axis=0).T)))
