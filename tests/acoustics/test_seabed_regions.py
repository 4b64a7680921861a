"""Seabed by region: the regional model, range-dependent radials and Bellhop's long-format bathymetry."""

from __future__ import annotations

import numpy as np
import pytest

from mute_console.acoustics.propagation import (
    InvalidEnvironmentError,
    RadialEnvironment,
    band_transmission_loss,
    get_model,
)
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS, TLTableSettings, bands_from_nominal
from mute_console.data.seabed import GRAVEL, SALISH_SEA_SEABED, SAND, SEABED_TYPES, SILT
from mute_console.errors import MuteError


def test_regions_give_the_published_seabed_types() -> None:
    points = {
        "Haro Strait abeam Sidney Island": (-123.22, 48.62, "gravel"),
        "Boundary Pass": (-123.05, 48.76, "gravel"),
        "Strait of Georgia basin west of the delta": (-123.40, 49.10, "silt"),
        "Roberts Bank delta front": (-123.15, 49.02, "sand"),
        "eastern Juan de Fuca": (-123.60, 48.25, "sand"),
    }
    lon = np.array([p[0] for p in points.values()])
    lat = np.array([p[1] for p in points.values()])
    assert SALISH_SEA_SEABED.type_at(lon, lat) == [p[2] for p in points.values()]
    assert set(SALISH_SEA_SEABED.types()) <= set(SEABED_TYPES)


def test_segments_are_validated() -> None:
    kw = {"range_m": [0.0, 5000.0], "depth_m": [80.0, 80.0], "ssp_depth_m": [0.0, 100.0]}
    kw["ssp_speed_m_s"] = [1480.0, 1480.0]
    with pytest.raises(InvalidEnvironmentError, match="start at 0"):
        RadialEnvironment(**kw, seabed=SAND, seabed_segments=((100.0, SAND),))  # type: ignore[arg-type]
    with pytest.raises(InvalidEnvironmentError, match="first seabed segment"):
        RadialEnvironment(**kw, seabed=SAND, seabed_segments=((0.0, GRAVEL),))  # type: ignore[arg-type]
    env = RadialEnvironment(**kw, seabed=SAND, seabed_segments=((0.0, SAND), (2000.0, SILT)))  # type: ignore[arg-type]
    assert env.seabed_at([0.0, 1999.0, 2000.0, 4000.0]) == [SAND, SAND, SILT, SILT]


def test_long_format_bathymetry_changes_tl_only_where_the_seabed_changes() -> None:
    bands = bands_from_nominal([200.0])
    ranges = np.array([1000.0, 3000.0, 8000.0, 9500.0])
    depths = np.array([10.0, 40.0])
    base = {"range_m": [0.0, 10000.0], "depth_m": [100.0, 100.0], "ssp_depth_m": [0.0, 120.0]}
    base["ssp_speed_m_s"] = [1480.0, 1480.0]
    model = get_model("bellhop-multiband", method="arrivals", beams=2000)

    def tl(**kw: object) -> np.ndarray:
        env = RadialEnvironment(**base, **kw)  # type: ignore[arg-type]
        return band_transmission_loss(model, env, bands, ranges, depths, mode="image")

    uniform = tl(seabed=SAND)
    same = tl(seabed=SAND, seabed_segments=((0.0, SAND), (5000.0, SAND)))
    np.testing.assert_allclose(same, uniform, atol=1e-9)  # 'LL' with one type == 'LS'
    softer = tl(seabed=SAND, seabed_segments=((0.0, SAND), (5000.0, SILT)))
    assert np.allclose(softer[0, :, :2], uniform[0, :, :2], atol=0.3)  # lit before the change
    assert np.all(softer[0, :, 2:] > uniform[0, :, 2:] + 1.0)  # a lossier seabed beyond 5 km


def test_table_settings_seabed_model() -> None:
    uniform = TLTableSettings()
    assert "seabed_model" not in uniform.to_json()  # canonical form of uniform tables
    regional = TLTableSettings(seabed_model="salish-sea-regions")
    assert TLTableSettings.from_json(regional.to_json()) == regional
    assert regional.digest() != uniform.digest()
    assert DEFAULT_TL_SETTINGS.seabed_model == "salish-sea-regions"  # the shipped table's
    with pytest.raises(MuteError, match="seabed_model"):
        TLTableSettings(seabed_model="mars")
