"""Choosing the TL field: bellhop table surrogate, analytic floor, auto."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from mute_console.acoustics.tl_field import AnalyticField, TransmissionLossField, field_by_name
from mute_console.acoustics.tl_table.store import DEFAULT_TABLE_PATH
from mute_console.errors import MuteError


def test_analytic_and_unknown() -> None:
    field = field_by_name("analytic", source_depth_m=8.0)
    assert isinstance(field, AnalyticField) and field.source_depth_m == 8.0
    assert isinstance(field, TransmissionLossField)
    with pytest.raises(MuteError, match="unknown TL field 'nope'"):
        field_by_name("nope")


def test_bellhop_needs_the_shipped_table() -> None:
    if DEFAULT_TABLE_PATH.is_file():
        assert field_by_name("bellhop").name == "bellhop-gridded"
        assert field_by_name("auto").name == "bellhop-gridded"
    else:
        with pytest.raises(MuteError):
            field_by_name("bellhop")
        assert field_by_name("auto").name == "analytic"


def test_a_table_is_decoded_once_per_process_until_it_changes(small_tl_table_path: Path) -> None:
    first = field_by_name("bellhop", table_path=small_tl_table_path)
    assert first.name == "bellhop-gridded"
    assert field_by_name("auto", table_path=small_tl_table_path) is first
    stat = small_tl_table_path.stat()
    os.utime(small_tl_table_path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    again = field_by_name("bellhop", table_path=small_tl_table_path)
    assert again is not first
    np.testing.assert_array_equal(
        again.tl_db(first.source_xy[0], first.source_xy[0] + [500.0, 0.0], 5.0),
        first.tl_db(first.source_xy[0], first.source_xy[0] + [500.0, 0.0], 5.0),
    )
    with pytest.raises(MuteError, match="no TL table at"):
        field_by_name("bellhop", table_path=small_tl_table_path.with_name("absent.nc"))
