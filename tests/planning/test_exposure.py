"""Exposure over a voyage: sampling, SEL integration, J_s, and agreement with a direct computation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics import metrics
from mute_console.acoustics.bands import STANDARD_BANDS, BandSet
from mute_console.acoustics.source_levels.jomopans_echo import band_levels_db
from mute_console.acoustics.tl_field import AnalyticField, TransmissionLossField
from mute_console.planning.exposure import sample_fractions, sample_times_s, sample_voyage, voyage_exposure
from mute_console.voyage import KN_M_S, Voyage


class ConstantField:
    """Test TL field: the same TL for every pair (dB)."""

    name = "constant"

    def __init__(self, tl_db: float, bands: BandSet = STANDARD_BANDS) -> None:
        self.bands = bands
        self._tl = tl_db

    def tl_db(
        self, source_xy: ArrayLike, receiver_xy: ArrayLike, receiver_depth_m: ArrayLike
    ) -> NDArray[np.float64]:
        shape = np.broadcast_shapes(
            np.shape(source_xy)[:-1], np.shape(receiver_xy)[:-1], np.shape(receiver_depth_m)
        )
        return np.full((*shape, len(self.bands)), self._tl)


def _straight_voyage(speed_kn: float, hours: float, n_legs: int) -> Voyage:
    times = np.linspace(0.0, hours * 3600.0, n_legs + 1)
    x = speed_kn * KN_M_S * times
    return Voyage(
        times_s=times, xy_m=np.column_stack([x, np.zeros_like(x)]), speeds_kn=np.full(n_legs, speed_kn)
    )


def test_sampling_covers_the_voyage() -> None:
    v = _straight_voyage(12.0, 2.0, 8)
    s = sample_voyage(v, substeps=5)
    assert s.times_s.shape == (40,)
    assert s.dt_s.sum() == pytest.approx(2 * 3600)
    assert s.times_s[0] == pytest.approx(2 * 3600 / 40 / 2)
    np.testing.assert_allclose(s.ship_xy_m[:, 0], 12.0 * KN_M_S * s.times_s)


def test_one_sample_time_rule() -> None:
    np.testing.assert_array_equal(sample_fractions(4), [0.125, 0.375, 0.625, 0.875])
    t = sample_times_s([0.0, 100.0], [100.0, 50.0], 2)
    np.testing.assert_array_equal(t, [25.0, 75.0, 112.5, 137.5])
    np.testing.assert_array_equal(sample_times_s(np.arange(3) * 60.0, 60.0, 2), [15, 45, 75, 105, 135, 165])
    with pytest.raises(ValueError, match="substeps"):
        sample_fractions(0)


def test_constant_received_level_gives_textbook_sel() -> None:
    v = _straight_voyage(10.0, 2.0, 20)
    field: TransmissionLossField = ConstantField(80.0)
    s = sample_voyage(v, 4)
    whales_xy = np.zeros((2, s.times_s.size, 2))
    e = voyage_exposure(s, "other", 200.0, whales_xy, np.ones((2, s.times_s.size)), field)
    nl = metrics.broadband_db(band_levels_db("other", 10.0, 200.0) - 80.0)
    # 2 h at constant NL: SEL = NL + 10 log10(2)
    np.testing.assert_allclose(e.sel_db, nl + 10 * math.log10(2.0), atol=1e-9)
    assert e.j_s_db == pytest.approx(float(nl + 10 * math.log10(2.0)))
    assert e.cumulative_sel_db[0, -1] == pytest.approx(e.sel_db[0])


def test_matches_direct_per_sample_loop() -> None:
    v = _straight_voyage(14.0, 1.0, 10)
    v = Voyage(v.times_s, v.xy_m, np.linspace(8, 16, 10))  # positions need not match speeds here
    s = sample_voyage(v, 3)
    field = AnalyticField()
    rng = np.random.default_rng(3)
    wxy = rng.uniform(-5000, 5000, size=(3, s.times_s.size, 2)) + np.array([20000.0, 3000.0])
    wz = rng.uniform(1, 50, size=(3, s.times_s.size))
    e = voyage_exposure(s, "bulker", 180.0, wxy, wz, field, weighting="nmfs-mf")
    from mute_console.acoustics.weighting import nmfs_mf_weighting_db

    w_db = nmfs_mf_weighting_db(STANDARD_BANDS.centre_hz)
    for w in range(3):
        energy = 0.0
        for i in range(s.times_s.size):
            sl = band_levels_db("bulker", s.speed_kn[i], 180.0)
            tl = field.tl_db(s.ship_xy_m[i], wxy[w, i], wz[w, i])
            nl = 10 * math.log10(np.sum(10 ** ((sl - tl + w_db) / 10)))
            energy += 10 ** (nl / 10) * s.dt_s[i]
        assert e.sel_db[w] == pytest.approx(10 * math.log10(energy / 3600), abs=1e-9)


def test_closer_whale_is_louder() -> None:
    v = _straight_voyage(12.0, 1.0, 10)
    s = sample_voyage(v, 5)
    near = np.broadcast_to([10000.0, 500.0], (1, s.times_s.size, 2))
    far = np.broadcast_to([10000.0, 8000.0], (1, s.times_s.size, 2))
    xy = np.concatenate([near, far])
    e = voyage_exposure(s, "other", 208.0, xy, np.full((2, s.times_s.size), 5.0), AnalyticField())
    assert e.sel_db[0] > e.sel_db[1] + 5


def test_shape_errors() -> None:
    v = _straight_voyage(12.0, 1.0, 4)
    s = sample_voyage(v, 2)
    with pytest.raises(ValueError, match="whale arrays"):
        voyage_exposure(s, "other", 200.0, np.zeros((1, 3, 2)), np.zeros((1, 3)), AnalyticField())
