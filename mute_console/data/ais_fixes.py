"""AIS fixes as arrays, and what an AIS file held: one vessel's fixes (:class:`AisRead`) or every vessel's
(:class:`AisFleet`) with their static data.

The readers of :mod:`mute_console.io.ais` fill these in; cleaning is in
:mod:`mute_console.data.ais_cleaning`, the baseline voyage in
:mod:`mute_console.planning.ais_baseline`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mute_console.data.geo import METRES_PER_NM, lonlat_to_utm, polyline_length_m
from mute_console.errors import MuteError

AisFormat = Literal["csv", "nmea"]


@dataclass(frozen=True)
class AisFixes:
    """AIS position fixes (one array entry per fix), in file order or cleaned (time-sorted)."""

    time_s: NDArray[np.float64]
    """Unix time (s, UTC); NaN when unknown."""
    lat_deg: NDArray[np.float64]
    lon_deg: NDArray[np.float64]
    sog_kn: NDArray[np.float64]
    """Reported speed over ground (kn); NaN when not available."""
    cog_deg: NDArray[np.float64]
    """Reported course over ground (deg true); NaN when not available or absent."""
    mmsi: NDArray[np.int64]
    """Vessel MMSI; 0 when the file has none."""
    line: NDArray[np.int64]
    """1-based line of the file the fix came from (first fragment for NMEA)."""

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def take(self, index: NDArray[np.int64] | NDArray[np.bool_]) -> AisFixes:
        """The fixes selected by an index array or boolean mask."""
        return AisFixes(
            self.time_s[index], self.lat_deg[index], self.lon_deg[index], self.sog_kn[index],
            self.cog_deg[index], self.mmsi[index], self.line[index],
        )  # fmt: skip

    @property
    def xy_m(self) -> NDArray[np.float64]:
        """Positions in UTM 10N (m), shape (n, 2)."""
        x, y = lonlat_to_utm(self.lon_deg, self.lat_deg)
        return np.column_stack([np.atleast_1d(x), np.atleast_1d(y)])

    @property
    def duration_s(self) -> float:
        """Time from the first to the last fix (s); meaningful once sorted."""
        return float(self.time_s[-1] - self.time_s[0]) if len(self) else 0.0

    @property
    def length_nm(self) -> float:
        """Length of the polyline through the fixes in their order (NM)."""
        if len(self) < 2:
            return 0.0
        return polyline_length_m(self.xy_m) / METRES_PER_NM

    @staticmethod
    def from_columns(
        time_s: Iterable[float],
        lat_deg: Iterable[float],
        lon_deg: Iterable[float],
        sog_kn: Iterable[float],
        cog_deg: Iterable[float] | None = None,
        mmsi: Iterable[int] | None = None,
        line: Iterable[int] | None = None,
    ) -> AisFixes:
        """Build from plain sequences (missing ``cog``: NaN, ``mmsi``: 0, ``line``: 1..n)."""
        t = np.asarray(list(time_s), dtype=float)
        n = t.shape[0]
        return AisFixes(
            time_s=t,
            lat_deg=np.asarray(list(lat_deg), dtype=float),
            lon_deg=np.asarray(list(lon_deg), dtype=float),
            sog_kn=np.asarray(list(sog_kn), dtype=float),
            cog_deg=np.full(n, np.nan) if cog_deg is None else np.asarray(list(cog_deg), dtype=float),
            mmsi=np.zeros(n, np.int64) if mmsi is None else np.asarray(list(mmsi), dtype=np.int64),
            line=np.arange(1, n + 1, dtype=np.int64) if line is None else np.asarray(list(line), np.int64),
        )


@dataclass(frozen=True)
class AisRead:
    """What :func:`read_ais` found in a file."""

    path: Path
    format: AisFormat
    fixes: AisFixes
    """Position fixes of the selected vessel, in file order, not yet cleaned."""
    skipped: dict[str, int] = field(default_factory=dict)
    """Rows or sentences that did not become fixes, by reason (e.g. ``bad checksum``, ``other mmsi``)."""
    message_types: dict[int, int] = field(default_factory=dict)
    """NMEA only: decoded messages by AIS message type."""
    vessel_names: dict[int, str] = field(default_factory=dict)
    """NMEA only: ship name by MMSI from type 5/19 messages."""

    @property
    def mmsi(self) -> int:
        """The vessel's MMSI (0 if the file has none)."""
        return int(self.fixes.mmsi[0]) if len(self.fixes) else 0


@dataclass(frozen=True)
class VesselStatic:
    """What AIS says about a vessel besides its positions (type 5, 19, 24 messages or CSV columns)."""

    mmsi: int
    name: str = ""
    ais_type: int | None = None
    """AIS ship type id 0-99; None when not given (or 0, 'not available')."""
    length_m: float | None = None
    """Length overall (m): to_bow + to_stern; None when not given."""


@dataclass(frozen=True)
class AisFleet:
    """Every vessel of an AIS file: all position fixes (not yet cleaned) and the vessels' static data."""

    path: Path
    format: AisFormat
    fixes: AisFixes
    statics: dict[int, VesselStatic]
    skipped: dict[str, int] = field(default_factory=dict)
    message_types: dict[int, int] = field(default_factory=dict)

    @property
    def mmsis(self) -> list[int]:
        """The vessels' MMSIs in order of first appearance (0: rows with no MMSI)."""
        return list(dict.fromkeys(int(m) for m in self.fixes.mmsi))

    def vessel(self, mmsi: int) -> AisFixes:
        """The fixes of one vessel, in file order."""
        return self.fixes.take(self.fixes.mmsi == int(mmsi))


AisReader = Callable[[Path, int | None], AisRead]
"""Reads an AIS file and keeps the vessel ``mmsi`` (None: the file's only one), e.g. ``io.ais.read_ais``."""


def iso_utc(unix_s: float) -> str:
    """ISO 8601 UTC text of a unix time (s), or ``"<t> s"`` when out of range."""
    try:
        return datetime.fromtimestamp(unix_s, tz=UTC).isoformat().replace("+00:00", "Z")
    except (ValueError, OverflowError, OSError):
        return f"{unix_s} s"


def ais_file_error(path: Path, problem: str) -> MuteError:
    """The one-line error about the AIS file ``path``."""
    return MuteError(f"AIS file {path}: {problem}")
