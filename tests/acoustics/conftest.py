"""Fixtures shared by the acoustics tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from mute_console.acoustics.tl_table import TLTableSettings, precompute

SMALL_TL_SETTINGS = TLTableSettings(
    spacing_km=2.0,
    max_sources=3,
    bands_hz=(125.0, 1000.0),
    n_radials=8,
    radius_km=4.0,
    range_max_step_m=250.0,
    depths_m=(5.0, 20.0, 50.0),
    model="analytic",
)
"""Three sources 2 km apart from the Vancouver berth: short radials (4 km), many end on land;
two bands, three receiver depths (m), the analytic model (about 2 s to precompute)."""


@pytest.fixture(scope="module")
def small_tl_table_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh :data:`SMALL_TL_SETTINGS` table file for each test module.

    Module scope on purpose: each module gets its own file, so no module reopens a netCDF
    file another module's fixtures may still hold open (see ``test_tl_surrogate.py``).
    """
    out = tmp_path_factory.mktemp("tl") / "small.nc"
    precompute(SMALL_TL_SETTINGS, out, workers=1, progress=False)
    return out
