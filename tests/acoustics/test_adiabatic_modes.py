"""Adiabatic normal modes (``adiabatic-modes``) and the modes/Bellhop hybrid (``modes-bellhop``)."""

from __future__ import annotations

import numpy as np
import pytest

from mute_console.acoustics.propagation import (
    InvalidEnvironmentError,
    RadialEnvironment,
    available_models,
    band_transmission_loss,
    get_model,
)
from mute_console.acoustics.propagation.adiabatic_modes import AdiabaticModesModel
from mute_console.acoustics.reference_check import GRAVEL, SAND
from mute_console.acoustics.tl_table.settings import bands_from_nominal
from mute_console.data.seabed import Seabed


def _wedge(start_m: float, end_m: float, length_m: float, seabed: Seabed = SAND) -> RadialEnvironment:
    return RadialEnvironment(
        range_m=np.array([0.0, length_m]),
        depth_m=np.array([start_m, end_m]),
        ssp_depth_m=np.array([0.0, 300.0]),
        ssp_speed_m_s=np.array([1485.0, 1482.0]),
        seabed=seabed,
    )


def test_registered() -> None:
    assert {"adiabatic-modes", "modes-bellhop"} <= set(available_models())


@pytest.mark.parametrize(("depth_m", "seabed"), [(50.0, SAND), (100.0, GRAVEL)])
def test_flat_band_tl_is_the_band_averaged_kraken_field(depth_m: float, seabed: Seabed) -> None:
    """In a flat waveguide adiabatic modes are the exact modal sum: only the node interpolation differs."""
    env = RadialEnvironment.flat(depth_m, 21000.0, seabed=seabed)
    r, z = np.array([500.0, 2000.0, 5000.0, 20000.0]), np.array([1.0, 8.0, 20.0])
    bands = bands_from_nominal([25.0, 50.0])
    modes = band_transmission_loss(
        get_model("adiabatic-modes", frequencies_per_band=6),
        env,
        bands,
        r,
        z,
        mode="image",
        absorption="none",
    )
    ref = band_transmission_loss(
        get_model("pelagic-kraken", leaky=True), env, bands, r, z,
        mode="coherent", frequencies_per_band=6, absorption="none",
    )  # fmt: skip
    assert np.median(np.abs(modes - ref)) < 0.2
    assert np.max(np.abs(modes - ref)) < 1.5


def test_an_upslope_radial_agrees_with_ram_pe() -> None:
    """Range dependence: a 150 -> 40 m slope over 8 km, 50 Hz band, against the full-wave PE."""
    env = _wedge(150.0, 40.0, 8200.0)
    r, z = np.array([1000.0, 2000.0, 4000.0, 6000.0, 8000.0]), np.array([2.0, 8.0, 20.0])
    bands = bands_from_nominal([50.0])
    modes = band_transmission_loss(
        get_model("adiabatic-modes", frequencies_per_band=4), env, bands, r, z, mode="image"
    )
    pe = band_transmission_loss(get_model("ram-pe", frequencies_per_band=4), env, bands, r, z, mode="image")
    diff = modes - pe
    assert np.all(np.isfinite(diff))
    assert np.median(np.abs(diff)) < 1.5
    assert np.max(np.abs(diff)) < 5.0


def test_modes_cut_off_in_shoaling_water_take_their_energy_with_them() -> None:
    """12.5 Hz up a slope to 8 m: the last trapped mode is cut off long before, so the field collapses."""
    env = _wedge(120.0, 8.0, 10000.0)
    bands = bands_from_nominal([12.5])
    tl = band_transmission_loss(
        get_model("adiabatic-modes"), env, bands, [1000.0, 9500.0], [4.0], mode="image"
    )
    assert tl[0, 0, 1] - tl[0, 0, 0] > 30.0


def test_surface_receiver_is_quieter_than_20_m_at_low_frequency() -> None:
    """The modes carry the surface images at both ends (issue: >= 10 dB at 1 km, 25-63 Hz)."""
    env = RadialEnvironment.flat(240.0, 1500.0, seabed=SAND)
    tl = band_transmission_loss(
        get_model("adiabatic-modes"), env, bands_from_nominal([31.5]), [1000.0], [1.0, 20.0], mode="image"
    )
    assert tl[0, 0, 0] - tl[0, 1, 0] >= 10.0


def test_nan_below_the_seabed_and_beyond_the_radial() -> None:
    env = RadialEnvironment(
        range_m=np.array([0.0, 1000.0, 2000.0]),
        depth_m=np.array([60.0, 30.0, 30.0]),
        ssp_depth_m=np.array([0.0, 60.0]),
        ssp_speed_m_s=np.array([1480.0, 1480.0]),
    )
    tl = get_model("adiabatic-modes").transmission_loss(env, [50.0], [500.0, 1500.0, 2500.0], [10.0, 45.0])
    assert np.isfinite(tl[0, :, 0]).all()
    assert np.isfinite(tl[0, 0, 1]) and np.isnan(tl[0, 1, 1])  # 45 m is below the 30 m seabed
    assert np.isnan(tl[0, :, 2]).all()  # beyond the radial


def test_ray_modes_and_elastic_seabeds_are_refused() -> None:
    model = get_model("adiabatic-modes")
    env = RadialEnvironment.flat(50.0, 2000.0)
    with pytest.raises(InvalidEnvironmentError, match="coherent"):
        model.transmission_loss(env, [50.0], [1000.0], [10.0], mode="incoherent")
    rock = RadialEnvironment.flat(
        50.0, 2000.0, seabed=Seabed(compressional_speed_m_s=3000.0, shear_speed_m_s=1200.0)
    )
    with pytest.raises(InvalidEnvironmentError, match="fluid"):
        model.transmission_loss(rock, [50.0], [1000.0], [10.0])


def test_radials_share_the_mode_nodes() -> None:
    """A second radial over the same water depths solves no KRAKENC node again."""
    model = get_model("adiabatic-modes", frequencies_per_band=3)
    assert isinstance(model, AdiabaticModesModel)
    bands = bands_from_nominal([40.0])
    band_transmission_loss(
        model, _wedge(90.0, 60.0, 3000.0), bands, [1000.0, 2500.0], [4.0, 20.0], mode="image"
    )
    assert model.last_cpu_s > 0.0
    band_transmission_loss(
        model, _wedge(80.0, 65.0, 2000.0), bands, [1000.0, 1500.0], [4.0, 20.0], mode="image"
    )
    assert model.last_cpu_s == 0.0


def test_the_hybrid_runs_modes_below_the_crossover_and_bellhop_from_it() -> None:
    env = _wedge(80.0, 60.0, 3000.0)
    bands = bands_from_nominal([50.0, 80.0, 100.0, 400.0])
    r, z = np.array([200.0, 1000.0, 2500.0]), np.array([2.0, 20.0])
    hybrid = get_model("modes-bellhop", beams=400, method="arrivals", modes_frequencies_per_band=3)
    tl = band_transmission_loss(hybrid, env, bands, r, z, mode="image")
    low = band_transmission_loss(
        get_model("adiabatic-modes", frequencies_per_band=3),
        env,
        bands_from_nominal([50.0, 80.0]),
        r,
        z,
        mode="image",
    )
    high = band_transmission_loss(
        get_model("bellhop-multiband", beams=400, method="arrivals"), env, bands_from_nominal([100.0, 400.0]),
        r, z, mode="image",
    )  # fmt: skip
    np.testing.assert_array_equal(tl[:2], low)
    np.testing.assert_array_equal(tl[2:], high)


def test_bad_options_are_refused() -> None:
    with pytest.raises(InvalidEnvironmentError):
        get_model("adiabatic-modes", node_ratio=2.0)
    with pytest.raises(InvalidEnvironmentError):
        get_model("modes-bellhop", crossover_hz=1.0)


def test_receiver_depths_off_any_grid_are_read_exactly() -> None:
    """Whale depths such as 1.22 m (KRAKEN returns its depths in single precision)."""
    env = RadialEnvironment.flat(100.0, 6000.0, seabed=SAND)
    z, r = np.array([1.22, 13.37]), np.array([1000.0, 5000.0])
    modes = get_model("adiabatic-modes").transmission_loss(env, [50.0], r, z, volume_absorption=False)
    ref = get_model("pelagic-kraken", leaky=True).transmission_loss(
        env, [50.0], r, z, volume_absorption=False
    )
    assert np.max(np.abs(modes - ref)) < 1.0
