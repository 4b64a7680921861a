"""Real AIS tracks as baseline voyages: import (CSV or raw NMEA), cleaning, resampling to fixed legs.

The MUTE-DSS paper compares each optimised voyage with the vessel's AIS-recorded
voyage. This module turns an AIS file into that baseline :class:`Voyage`.

Accepted files (the format is sniffed from the content, or forced with ``fmt``)
-------------------------------------------------------------------------------
**CSV** -- one position report per row, a header row, optional ``#`` comment
lines anywhere, delimiter ``,`` ``;`` tab or ``|``. Column names are matched
case-insensitively ignoring ``_``/spaces, so MarineCadastre headers work:

=========  =====================================================  ===========
column     accepted header names                                  unit
=========  =====================================================  ===========
time       timestamp, basedatetime, datetime, time, utc, ...      ISO 8601 text
                                                                  (naive = UTC)
                                                                  or unix s / ms
lat        lat, latitude                                          deg N
lon        lon, long, longitude, lng                              deg E
sog        sog, speed, speed_kn, speedoverground                  kn
cog        cog, course, courseoverground (optional)               deg true
mmsi       mmsi, userid (optional; needed to pick one vessel)     --
=========  =====================================================  ===========

**NMEA** -- one ``!AIVDM``/``!AIVDO`` sentence per line (any talker, e.g.
``!BSVDM``), optionally preceded by an NMEA 4.10 tag block
(``\\c:1721052000,s:station*hh\\!AIVDM,...``) and/or a leading timestamp column
(``2024-07-15T14:00:00Z,!AIVDM,...`` or ``1721052000 !AIVDM,...``), or followed
by a trailing unix time after the checksum (``...*hh,1721052000``). The fix time
is the tag block's ``c:`` receiver time (unix s, or ms when > 1e11), else the
leading, else the trailing timestamp. Multi-fragment messages are reassembled
(per sentence type VDM/VDO, channel and sequence id; the time is the first
fragment's). Position reports of types 1, 2, 3 (class A), 18 and 19 (class B)
become fixes; type 5/19 ship names are kept; other sentences, bad checksums and
incomplete multi-part messages are counted and skipped. ``#`` lines and blank
lines are ignored.

Either format may hold several vessels: ``mmsi=`` picks one; without it a file
with more than one MMSI is an error.

Cleaning (:func:`clean_track`, every dropped fix gets one reason)
-----------------------------------------------------------------
``no_time`` (no/unreadable time, or outside 1980-2100), ``not_available``
(lat 91 or lon 181, the AIS default), ``out_of_range`` (outside +-90/+-180 deg, non-numeric, or 0,0),
``duplicate`` (within ``duplicate_window_s`` of the previous kept fix: the same
report heard twice), ``on_land`` (with an environment: no sea within
``land_tolerance_m``), ``speed_outlier`` (implied speed to both neighbours above
``max_speed_kn``: a position jump).

Resampling (:func:`resample_track`): positions are interpolated linearly in
UTM 10N at ``n_legs + 1`` equally spaced times; each leg's speed is the
distance between its end points over its duration. Gaps between fixes longer
than ``gap_s`` are bridged the same way and reported.
"""

from __future__ import annotations

import io
import math
import re
import warnings
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from mute_console.data.geo import (
    KNOT_M_S,
    METRES_PER_NM,
    lonlat_to_utm,
    polyline_length_m,
    segment_lengths_m,
    utm_to_latlon,
)
from mute_console.errors import MuteError
from mute_console.voyage import Voyage

if TYPE_CHECKING:
    from mute_console.data.environment import Environment
    from mute_console.scenario import Scenario

AisFormat = Literal["csv", "nmea"]

POSITION_TYPES: frozenset[int] = frozenset({1, 2, 3, 18, 19})
"""AIS message types that carry a position report."""

SOG_NOT_AVAILABLE_KN = 102.3
COG_NOT_AVAILABLE_DEG = 360.0
LAT_NOT_AVAILABLE_DEG = 91.0
LON_NOT_AVAILABLE_DEG = 181.0

DROP_REASONS: tuple[str, ...] = (
    "no_time",
    "not_available",
    "out_of_range",
    "duplicate",
    "on_land",
    "speed_outlier",
)
"""Why :func:`clean_track` drops a fix, in the order the checks run."""

EARLIEST_TIME_S = 315_532_800.0
"""1980-01-01T00:00:00Z (unix s): earlier fix times (e.g. seconds from an unknown start) count as no time."""
LATEST_TIME_S = 4_102_444_800.0
"""2100-01-01T00:00:00Z (unix s): later fix times count as no time."""
DEFAULT_MAX_SPEED_KN = 30.0
DEFAULT_GAP_S = 15 * 60.0
DEFAULT_DUPLICATE_WINDOW_S = 1.0
DEFAULT_LAND_TOLERANCE_M = 200.0
BASELINE_LABEL = "baseline (AIS)"

_COLUMN_ALIASES: dict[str, tuple[str, ...]] = {
    "time": (
        "timestamp", "basedatetime", "datetime", "time", "timeutc", "utc", "timestamputc",
        "datetimeutc", "ts", "epoch", "unixtime", "postime", "msgtime",
    ),
    "lat": ("lat", "latitude", "latdeg"),
    "lon": ("lon", "long", "longitude", "lng", "londeg"),
    "sog": ("sog", "speed", "speedkn", "sogkn", "speedknots", "speedoverground"),
    "cog": ("cog", "course", "cogdeg", "courseoverground"),
    "mmsi": ("mmsi", "userid", "mmsinumber"),
}  # fmt: skip
_REQUIRED_COLUMNS = ("time", "lat", "lon", "sog")
_NMEA_SENTENCE = re.compile(r"![A-Z]{2}VD[MO],", re.IGNORECASE)
_CHECKSUM_END = re.compile(r"\*[0-9A-Fa-f]{2}")


# --------------------------------------------------------------------------- data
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
class Cleaning:
    """Result of :func:`clean_track`."""

    track: AisFixes
    """The kept fixes, sorted by time."""
    reasons: NDArray[np.str_]
    """Per input fix: ``""`` when kept, else one of :data:`DROP_REASONS`."""
    input: AisFixes
    land_checked: bool

    @property
    def dropped(self) -> dict[str, int]:
        """Number of dropped fixes by reason (every reason listed, zeros included)."""
        counts = Counter(str(r) for r in self.reasons if r)
        return {r: counts.get(r, 0) for r in DROP_REASONS}

    @property
    def n_dropped(self) -> int:
        return int(np.count_nonzero(self.reasons != ""))

    def dropped_fixes(self, reason: str | None = None) -> AisFixes:
        """The input fixes dropped (for ``reason``, or for any reason), in input order."""
        mask = self.reasons != "" if reason is None else self.reasons == reason
        return self.input.take(mask)


@dataclass(frozen=True)
class Gap:
    """A stretch between two consecutive cleaned fixes longer than the gap threshold."""

    start_s: float
    """Time of the fix before the gap (s from the first cleaned fix)."""
    end_s: float
    """Time of the fix after the gap (s from the first cleaned fix)."""
    distance_nm: float
    """Straight-line distance bridged (NM)."""

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def implied_speed_kn(self) -> float:
        """Mean speed across the gap (kn)."""
        return self.distance_nm * METRES_PER_NM / max(self.duration_s, 1e-9) / KNOT_M_S

    def describe(self) -> str:
        return (
            f"{self.duration_s / 60:.1f} min without fixes from t={self.start_s / 60:.1f} min "
            f"({self.distance_nm:.2f} NM bridged at {self.implied_speed_kn:.1f} kn)"
        )


@dataclass(frozen=True)
class AisBaseline:
    """An AIS file turned into a baseline voyage, with everything found on the way."""

    read: AisRead
    cleaning: Cleaning
    gaps: tuple[Gap, ...]
    voyage: Voyage
    """The resampled voyage: label ``baseline (AIS)``, ``synthetic=False``."""
    window_s: tuple[float, float]
    """Unix times (s) of departure and arrival."""

    @property
    def track(self) -> AisFixes:
        """The cleaned fixes."""
        return self.cleaning.track

    @property
    def route_xy_m(self) -> NDArray[np.float64]:
        """Route polyline (UTM 10N m): cleaned fixes inside the window, with the window's end points."""
        t = self.track.time_s
        t0, t1 = self.window_s
        inner = self.track.xy_m[(t > t0) & (t < t1)]
        return np.vstack([self.voyage.xy_m[:1], inner, self.voyage.xy_m[-1:]])

    @property
    def speed_profile(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(leg mid-times in s from departure, leg speeds in kn) of the resampled voyage."""
        t = self.voyage.times_s
        return 0.5 * (t[:-1] + t[1:]), self.voyage.speeds_kn

    @property
    def tdt_nm(self) -> float:
        """Total distance travelled by the resampled voyage (NM)."""
        return self.voyage.tdt_nm

    @property
    def eta_h(self) -> float:
        """Voyage duration (h)."""
        return self.voyage.eta_h

    @property
    def track_length_nm(self) -> float:
        """Length of the route polyline through the cleaned fixes (NM)."""
        return polyline_length_m(self.route_xy_m) / METRES_PER_NM

    @property
    def departure_latlon(self) -> tuple[float, float]:
        lat, lon = utm_to_latlon(*self.voyage.xy_m[0])
        return float(lat), float(lon)

    @property
    def destination_latlon(self) -> tuple[float, float]:
        lat, lon = utm_to_latlon(*self.voyage.xy_m[-1])
        return float(lat), float(lon)

    def summary(self) -> dict[str, object]:
        """A JSON-friendly report of the import, cleaning and resampling."""
        dep, dst = self.departure_latlon, self.destination_latlon
        return {
            "file": str(self.read.path),
            "format": self.read.format,
            "mmsi": self.read.mmsi,
            "vessel_name": self.read.vessel_names.get(self.read.mmsi, ""),
            "fixes_read": len(self.read.fixes),
            "fixes_kept": len(self.track),
            "skipped": dict(self.read.skipped),
            "dropped": self.cleaning.dropped,
            "land_checked": self.cleaning.land_checked,
            "gaps": [
                {
                    "start_s": g.start_s,
                    "end_s": g.end_s,
                    "duration_s": g.duration_s,
                    "distance_nm": g.distance_nm,
                }
                for g in self.gaps
            ],
            "start_utc": _iso(self.window_s[0]),
            "end_utc": _iso(self.window_s[1]),
            "departure": {"lat": dep[0], "lon": dep[1]},
            "destination": {"lat": dst[0], "lon": dst[1]},
            "eta_h": self.eta_h,
            "tdt_nm": self.tdt_nm,
            "track_length_nm": self.track_length_nm,
            "n_legs": self.voyage.n_legs,
            "speed_kn": {
                "min": float(self.voyage.speeds_kn.min()),
                "max": float(self.voyage.speeds_kn.max()),
            },
        }


# ------------------------------------------------------------------ small helpers
def _iso(unix_s: float) -> str:
    try:
        return datetime.fromtimestamp(unix_s, tz=UTC).isoformat().replace("+00:00", "Z")
    except (ValueError, OverflowError, OSError):
        return f"{unix_s} s"


def _epoch_s(value: float) -> float:
    """Unix time in s from a number that may be in ms (> 1e11)."""
    return value / 1000.0 if abs(value) > 1e11 else value


def parse_time(text: str) -> float | None:
    """Unix time (s) from ``text``: unix s or ms, or ISO 8601 (naive = UTC); ``None`` if unreadable."""
    text = text.strip()
    if not text:
        return None
    try:
        number = float(text)
    except ValueError:
        pass
    else:
        return _epoch_s(number) if math.isfinite(number) else None
    try:
        stamp = datetime.fromisoformat(text.replace("/", "-"))
    except ValueError:
        return None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=UTC)
    return stamp.timestamp()


def _fail(path: Path, problem: str) -> MuteError:
    return MuteError(f"AIS file {path}: {problem}")


def _read_text(path: Path) -> str:
    if not path.exists():
        raise MuteError(f"AIS file not found: {path}")
    if not path.is_file():
        raise _fail(path, "not a regular file")
    data = path.read_bytes()
    if not data.strip():
        raise _fail(path, "file is empty")
    if b"\x00" in data[:65536]:
        raise _fail(path, "binary data, not a CSV or NMEA text file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _content_lines(text: str) -> list[tuple[int, str]]:
    """(1-based line number, stripped text) of the lines that are neither blank nor ``#`` comments."""
    return [(i, s) for i, raw in enumerate(text.splitlines(), start=1) if (s := raw.strip()) and s[0] != "#"]


def sniff_format(text: str) -> AisFormat:
    """``"nmea"`` if the first content lines hold AIVDM/AIVDO sentences or tag blocks, else ``"csv"``."""
    seen = 0
    for raw in io.StringIO(text):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("\\") or _NMEA_SENTENCE.search(line):
            return "nmea"
        seen += 1
        if seen >= 20:
            break
    return "csv"


# ---------------------------------------------------------------------------- CSV
def _normalise(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def _find_columns(header: Sequence[str]) -> tuple[dict[str, str], list[str]]:
    """Map canonical names (time, lat, ...) to the file's column names; also list missing required ones."""
    by_norm: dict[str, str] = {}
    for name in header:
        by_norm.setdefault(_normalise(str(name)), str(name))
    found: dict[str, str] = {}
    for canon, aliases in _COLUMN_ALIASES.items():
        for alias in aliases:
            if alias in by_norm:
                found[canon] = by_norm[alias]
                break
    missing = [c for c in _REQUIRED_COLUMNS if c not in found]
    return found, missing


def _csv_times(values: object) -> NDArray[np.float64]:
    """Unix times (s) of a CSV time column: all numeric (unix s, or ms when > 1e11) or date-time text."""
    import pandas as pd

    series = pd.Series(values)
    text = series.astype(str).str.strip()
    present = series.notna() & (text != "")
    numeric = pd.to_numeric(series, errors="coerce")
    if present.any() and numeric[present].notna().all():
        out = numeric.to_numpy(dtype=float)
        return np.where(np.abs(out) > 1e11, out / 1000.0, out)
    stamps = pd.to_datetime(text, utc=True, errors="coerce", format="ISO8601")
    retry = stamps.isna() & present
    if retry.any():  # other spellings (e.g. 2024/07/15 14:00:00), parsed one by one
        other = pd.to_datetime(text.where(retry, ""), utc=True, errors="coerce", format="mixed")
        stamps = stamps.where(~retry, other)
    us = stamps.dt.tz_convert(None).to_numpy(dtype="datetime64[us]")
    out = us.astype(np.int64) / 1e6
    out[np.isnat(us)] = np.nan
    return out


def read_ais_csv(
    path: str | Path, text: str | None = None, statics: dict[int, VesselStatic] | None = None
) -> AisFixes:
    """All fixes of a CSV file (every vessel), in file order.

    Unreadable values become NaN (and are dropped later by :func:`clean_track`);
    a missing required column or a malformed table raises :class:`MuteError`.
    With ``statics``, the optional ship type, length (m) and name columns
    (:data:`STATIC_COLUMN_ALIASES`) are added to it by MMSI (first valid value).
    """
    import pandas as pd

    path = Path(path)
    text = _read_text(path) if text is None else text
    lines = _content_lines(text)
    if not lines:
        raise _fail(path, "no header or data rows (only comments or blank lines)")
    header_line = lines[0][1]
    sep = max((",", ";", "\t", "|"), key=header_line.count)
    body = "\n".join(line for _, line in lines)
    try:
        header = pd.read_csv(io.StringIO(body), sep=sep, nrows=0, skipinitialspace=True)
        columns, missing = _find_columns(list(header.columns))
        if missing:
            accepted = "; ".join(f"{c}: {', '.join(_COLUMN_ALIASES[c][:4])}" for c in missing)
            raise _fail(path, f"missing column(s) {', '.join(missing)} (accepted names {accepted})")
        with warnings.catch_warnings():  # a row longer than the header: corrupt, not an index column
            warnings.simplefilter("error", pd.errors.ParserWarning)
            table = pd.read_csv(
                io.StringIO(body),
                sep=sep,
                dtype={columns["time"]: str},
                skipinitialspace=True,
                index_col=False,
            )
    except (pd.errors.ParserError, pd.errors.ParserWarning, pd.errors.EmptyDataError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if isinstance(exc, pd.errors.ParserWarning):
            first = "a data row has more fields than the header"
        raise _fail(path, f"malformed CSV: {first}") from None
    if table.empty:
        raise _fail(path, "header but no data rows")

    def numbers(canon: str) -> NDArray[np.float64]:
        if canon not in columns:
            return np.full(len(table), np.nan)
        return pd.to_numeric(table[columns[canon]], errors="coerce").to_numpy(float)

    sog = numbers("sog")
    cog = numbers("cog")
    sog = np.where((sog >= SOG_NOT_AVAILABLE_KN - 0.05) | (sog < 0), np.nan, sog)
    cog = np.where((cog >= COG_NOT_AVAILABLE_DEG) | (cog < 0), np.nan, cog)
    mmsi_f = numbers("mmsi")
    mmsi = np.where((mmsi_f > 0) & (mmsi_f < 1e9), mmsi_f, 0).astype(np.int64)
    data_lines = [n for n, _ in lines[1:]]
    if len(data_lines) != len(table):  # quoted fields spanning lines: fall back to row numbers
        data_lines = list(range(2, len(table) + 2))
    if statics is not None:
        _csv_statics(table, mmsi, statics)
    fixes = AisFixes(
        time_s=_csv_times(table[columns["time"]]),
        lat_deg=numbers("lat"),
        lon_deg=numbers("lon"),
        sog_kn=sog,
        cog_deg=cog,
        mmsi=mmsi,
        line=np.asarray(data_lines, dtype=np.int64),
    )
    return fixes


# --------------------------------------------------------------------------- NMEA
def _split_line(line: str) -> tuple[str, float | None, float | None]:
    """(sentence incl. tag block, leading time, trailing time) of one NMEA line."""
    starts = [k for k in (line.find("\\"), line.find("!")) if k >= 0]
    k = min(starts) if starts else 0
    lead = parse_time(line[:k].strip(" ,;\t")) if k else None
    body = line[k:]
    trail: float | None = None
    # the last checksum ends the sentence; anything after it may be a unix time
    ends = list(_CHECKSUM_END.finditer(body))
    if ends and ends[-1].end() < len(body):
        rest = body[ends[-1].end() :].strip(" ,;\t")
        body = body[: ends[-1].end()]
        trail = parse_time(rest)
    return body, lead, trail


def _tag_time(sentence: object) -> tuple[float | None, bool]:
    """(receiver time in unix s from the tag block's ``c:``, tag block checksum valid)."""
    tag = getattr(sentence, "tag_block", None)
    if tag is None:
        return None, True
    tag.init()
    if not tag.is_valid:
        return None, False
    stamp = tag.receiver_timestamp
    if stamp is None:
        return None, True
    try:
        return _epoch_s(float(stamp)), True
    except ValueError:
        return None, True


def read_ais_nmea(
    path: str | Path, text: str | None = None, statics: dict[int, VesselStatic] | None = None
) -> tuple[AisFixes, dict[str, int], dict[int, int], dict[int, str]]:
    """All position fixes of an NMEA file (every vessel), in file order.

    Returns (fixes, skipped sentences by reason, decoded messages by AIS type,
    ship names by MMSI). See the module docstring for the accepted line forms.
    With ``statics``, the ship type and length of type 5, 19 and 24 messages are
    added to it by MMSI.
    """
    from pyais.decode import decode_nmea_line
    from pyais.exceptions import AISBaseException, UnknownMessageException
    from pyais.messages import AISSentence

    path = Path(path)
    text = _read_text(path) if text is None else text
    skipped: Counter[str] = Counter()
    types: Counter[int] = Counter()
    names: dict[int, str] = {}
    rows: list[tuple[float, float, float, float, float, int, int]] = []
    pending: dict[tuple[str, str, int | None, int], list[tuple[AISSentence, float | None, int]]] = {}

    def finish(parts: list[tuple[AISSentence, float | None, int]]) -> None:
        times = [t for _, t, _ in parts if t is not None]
        lineno = parts[0][2]
        try:
            sentence = AISSentence.assemble_from_iterable([p for p, _, _ in parts])
            msg = sentence.decode()
        except (AISBaseException, ValueError, IndexError, KeyError):
            skipped["undecodable message"] += 1
            return
        kind = int(msg.msg_type)
        types[kind] += 1
        mmsi = int(getattr(msg, "mmsi", 0) or 0)
        shipname = getattr(msg, "shipname", None)
        if kind in (5, 19) and shipname:
            names[mmsi] = str(shipname).strip(" @")
        if statics is not None and kind in (5, 19, 24):
            _add_static(statics, mmsi, msg)
        if kind not in POSITION_TYPES:
            return
        try:  # a truncated payload decodes its missing fields as None
            lat, lon, speed, course = (float(v) for v in (msg.lat, msg.lon, msg.speed, msg.course))
        except (TypeError, ValueError):
            skipped["undecodable message"] += 1
            return
        rows.append((
            times[0] if times else np.nan,
            lat,
            lon,
            np.nan if speed >= SOG_NOT_AVAILABLE_KN - 0.05 else speed,
            np.nan if course >= COG_NOT_AVAILABLE_DEG else course,
            mmsi,
            lineno,
        ))  # fmt: skip

    n_sentences = 0
    for lineno, line in _content_lines(text):
        body, lead, trail = _split_line(line)
        try:
            sentence = decode_nmea_line(body.encode("ascii", errors="replace"))
        except UnknownMessageException:
            skipped["not an AIS sentence"] += 1
            continue
        except AISBaseException:
            skipped["malformed sentence"] += 1
            continue
        except (ValueError, IndexError):
            skipped["malformed sentence"] += 1
            continue
        if not isinstance(sentence, AISSentence):
            skipped["not an AIS sentence"] += 1
            continue
        n_sentences += 1
        if not sentence.is_valid:
            skipped["bad checksum"] += 1
            continue
        tag_time, tag_ok = _tag_time(sentence)
        if not tag_ok:
            skipped["bad tag block checksum"] += 1
            continue
        when = tag_time if tag_time is not None else (lead if lead is not None else trail)
        if sentence.frag_cnt == 1:
            finish([(sentence, when, lineno)])
            continue
        key = (sentence.type, sentence.channel, sentence.seq_id, sentence.frag_cnt)
        parts = pending.get(key)
        if sentence.frag_num == 1:
            if parts:
                skipped["incomplete multi-part message"] += 1
            pending[key] = [(sentence, when, lineno)]
            continue
        if not parts or parts[-1][0].frag_num != sentence.frag_num - 1:
            skipped["incomplete multi-part message"] += 1
            pending.pop(key, None)
            continue
        parts.append((sentence, when, lineno))
        if sentence.frag_num == sentence.frag_cnt:
            finish(pending.pop(key))
    skipped["incomplete multi-part message"] += len(pending)
    if n_sentences == 0:
        raise _fail(path, "no AIVDM/AIVDO sentences found (corrupt file, or not NMEA)")
    arr = np.asarray(rows, dtype=float).reshape(-1, 7)
    fixes = AisFixes(
        arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4],
        arr[:, 5].astype(np.int64), arr[:, 6].astype(np.int64),
    )  # fmt: skip
    return fixes, {k: v for k, v in skipped.items() if v}, dict(sorted(types.items())), names


def _select_vessel(path: Path, fixes: AisFixes, mmsi: int | None) -> tuple[AisFixes, int]:
    """Fixes of one vessel (``mmsi``, or the file's only one) and the number of other vessels' fixes."""
    present = sorted({int(m) for m in fixes.mmsi if m})
    if mmsi is not None:
        mask = fixes.mmsi == int(mmsi)
        if not mask.any():
            listed = ", ".join(map(str, present[:8])) or "none"
            raise _fail(path, f"no fixes for MMSI {mmsi} (MMSIs in the file: {listed})")
        return fixes.take(mask), int(np.count_nonzero(~mask))
    if len(present) > 1:
        listed = ", ".join(map(str, present[:8])) + (" ..." if len(present) > 8 else "")
        raise _fail(path, f"holds {len(present)} vessels (MMSI {listed}); choose one with mmsi=")
    return fixes, 0


def read_ais(path: str | Path, mmsi: int | None = None, fmt: AisFormat | None = None) -> AisRead:
    """Read an AIS CSV or NMEA file (format sniffed unless ``fmt``) and keep one vessel's fixes.

    ``mmsi`` selects the vessel; without it the file must hold a single MMSI.
    Raises :class:`MuteError` naming the file for a missing, empty, binary or
    malformed file, a missing column, or no position reports.
    """
    path = Path(path)
    text = _read_text(path)
    fmt = fmt or sniff_format(text)
    skipped: dict[str, int] = {}
    types: dict[int, int] = {}
    names: dict[int, str] = {}
    if fmt == "csv":
        fixes = read_ais_csv(path, text)
    elif fmt == "nmea":
        fixes, skipped, types, names = read_ais_nmea(path, text)
    else:
        raise MuteError(f"unknown AIS format {fmt!r}; use 'csv' or 'nmea'")
    if len(fixes) == 0:
        raise _fail(path, "no AIS position reports (types 1, 2, 3, 18, 19) found")
    fixes, others = _select_vessel(path, fixes, mmsi)
    if others:
        skipped = {**skipped, "other mmsi": others}
    return AisRead(path, fmt, fixes, skipped, types, names)


# ------------------------------------------------------------------------ cleaning
def _on_land(env: Environment, fixes: AisFixes, tolerance_m: float) -> NDArray[np.bool_]:
    """Fixes on the grid with no sea cell within ``tolerance_m`` (m); off-grid fixes are not flagged."""
    xy = fixes.xy_m
    x, y = xy[:, 0], xy[:, 1]
    on_grid = np.isfinite(env.depth_xy(x, y))
    wet = np.asarray(env.is_water_xy(x, y), dtype=bool)
    if tolerance_m > 0:
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            scale = tolerance_m / math.hypot(dx, dy)
            wet |= np.asarray(env.is_water_xy(x + dx * scale, y + dy * scale), dtype=bool)
    return on_grid & ~wet


def _speed_outliers(
    t: NDArray[np.float64], xy: NDArray[np.float64], max_speed_kn: float
) -> NDArray[np.bool_]:
    """Mask of time-sorted fixes whose implied speed to their kept neighbours exceeds ``max_speed_kn``.

    Repeatedly drops the worst *spike* (a fix both reached and left faster than
    the limit; an end fix whose only segment is too fast while the next one is
    fine). A too-fast segment that is no spike (e.g. two jumped fixes in a row)
    loses its later fix, then spike removal resumes.
    """
    n = t.shape[0]
    bad = np.zeros(n, dtype=bool)
    while True:
        idx = np.flatnonzero(~bad)
        if idx.size < 3:
            return bad
        dist = segment_lengths_m(xy[idx])
        v = dist / np.maximum(np.diff(t[idx]), 1e-9) / KNOT_M_S
        fast = v > max_speed_kn
        if not fast.any():
            return bad
        score = np.zeros(idx.size)
        score[1:-1] = np.where(fast[:-1] & fast[1:], np.minimum(v[:-1], v[1:]), 0.0)
        if fast[0] and not fast[1]:
            score[0] = v[0]
        if fast[-1] and not fast[-2]:
            score[-1] = v[-1]
        if score.max() > 0:
            bad[idx[int(np.argmax(score))]] = True
        else:
            bad[idx[int(np.flatnonzero(fast)[0]) + 1]] = True


def clean_track(
    fixes: AisFixes,
    env: Environment | None = None,
    max_speed_kn: float = DEFAULT_MAX_SPEED_KN,
    duplicate_window_s: float = DEFAULT_DUPLICATE_WINDOW_S,
    land_tolerance_m: float = DEFAULT_LAND_TOLERANCE_M,
) -> Cleaning:
    """Sort by time and drop bad fixes, each with one reason (see :data:`DROP_REASONS`).

    ``max_speed_kn`` (kn) is the implied speed above which a position jump is
    an outlier; ``duplicate_window_s`` (s) the time within which a second fix
    is a duplicate of the previous kept one; with ``env``, a fix with no sea
    within ``land_tolerance_m`` (m, one 200 m grid cell by default) is on land.
    """
    n = len(fixes)
    reasons = np.full(n, "", dtype="<U16")
    t, lat, lon = fixes.time_s, fixes.lat_deg, fixes.lon_deg
    with np.errstate(invalid="ignore"):
        reasons[~((t >= EARLIEST_TIME_S) & (t <= LATEST_TIME_S))] = "no_time"
    not_available = (lat == LAT_NOT_AVAILABLE_DEG) | (lon == LON_NOT_AVAILABLE_DEG)
    reasons[not_available & (reasons == "")] = "not_available"
    with np.errstate(invalid="ignore"):
        out = ~np.isfinite(lat) | ~np.isfinite(lon) | (np.abs(lat) > 90) | (np.abs(lon) > 180)
    out |= (lat == 0) & (lon == 0)
    reasons[out & (reasons == "")] = "out_of_range"

    order = np.flatnonzero(reasons == "")
    order = order[np.argsort(t[order], kind="stable")]
    kept: list[int] = []
    last = -np.inf
    for i in order:
        if t[i] - last <= duplicate_window_s:
            reasons[i] = "duplicate"
        else:
            kept.append(int(i))
            last = t[i]
    order = np.asarray(kept, dtype=np.int64)

    if env is not None and order.size:
        land = _on_land(env, fixes.take(order), land_tolerance_m)
        reasons[order[land]] = "on_land"
        order = order[~land]
    if order.size >= 3:
        jumps = _speed_outliers(t[order], fixes.take(order).xy_m, max_speed_kn)
        reasons[order[jumps]] = "speed_outlier"
        order = order[~jumps]
    return Cleaning(track=fixes.take(order), reasons=reasons, input=fixes, land_checked=env is not None)


def find_gaps(track: AisFixes, gap_s: float = DEFAULT_GAP_S) -> tuple[Gap, ...]:
    """Intervals between consecutive (time-sorted) fixes longer than ``gap_s`` (s)."""
    if len(track) < 2:
        return ()
    dt = np.diff(track.time_s)
    dist = segment_lengths_m(track.xy_m)
    t0 = track.time_s[0]
    return tuple(
        Gap(float(track.time_s[k] - t0), float(track.time_s[k + 1] - t0), float(dist[k]) / METRES_PER_NM)
        for k in np.flatnonzero(dt > gap_s)
    )


# ---------------------------------------------------------------------- resampling
def resample_track(
    track: AisFixes,
    n_legs: int,
    start_s: float | None = None,
    end_s: float | None = None,
    label: str = BASELINE_LABEL,
) -> Voyage:
    """The cleaned track as ``n_legs`` fixed-duration legs from ``start_s`` to ``end_s`` (unix s).

    The window defaults to the first and last fix. Positions are interpolated
    linearly in UTM 10N (m); leg speeds are leg length / leg duration (kn).
    """
    if n_legs < 1:
        raise MuteError(f"n_legs must be at least 1, got {n_legs}")
    if len(track) < 2:
        raise MuteError(f"an AIS track needs at least 2 fixes to resample, got {len(track)}")
    t = track.time_s
    t0 = float(t[0]) if start_s is None else float(start_s)
    t1 = float(t[-1]) if end_s is None else float(end_s)
    if not t0 < t1:
        raise MuteError(f"AIS window is empty: start {_iso(t0)} is not before end {_iso(t1)}")
    if t0 < t[0] - 1e-6 or t1 > t[-1] + 1e-6:
        raise MuteError(
            f"AIS window {_iso(t0)} -> {_iso(t1)} is outside the track ({_iso(t[0])} -> {_iso(t[-1])})"
        )
    times = np.linspace(t0, t1, n_legs + 1)
    xy = track.xy_m
    pos = np.column_stack([np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])])
    dt = np.diff(times)
    speeds = segment_lengths_m(pos) / dt / KNOT_M_S
    return Voyage(
        times_s=times - t0,
        xy_m=pos,
        speeds_kn=speeds,
        label=label,
        synthetic=False,
        notes={"start_utc": _iso(t0), "end_utc": _iso(t1)},
    )


def _window_seconds(value: float | str | datetime | None) -> float | None:
    if value is None or isinstance(value, (int, float)):
        return None if value is None else float(value)
    if isinstance(value, datetime):
        return (value if value.tzinfo else value.replace(tzinfo=UTC)).timestamp()
    parsed = parse_time(value)
    if parsed is None:
        raise MuteError(f"unreadable AIS window time {value!r}; use ISO 8601 or unix seconds")
    return parsed


MAX_DRY_FRACTION = 0.05
"""Share of a resampled AIS voyage's samples that may fall on land cells (coarse grid at the berths)."""


def _dry_samples(voyage: Voyage, env: Environment, per_leg: int = 4) -> tuple[int, int]:
    """(on land, total) of ``per_leg`` evenly spaced points on each leg of ``voyage``."""
    f = (np.arange(per_leg) + 0.5) / per_leg
    a, b = voyage.xy_m[:-1, None, :], voyage.xy_m[1:, None, :]
    pts = (a + (b - a) * f[None, :, None]).reshape(-1, 2)
    wet = np.asarray(env.is_water_xy(pts[:, 0], pts[:, 1]), dtype=bool)
    return int((~wet).sum()), int(wet.size)


def load_ais_baseline(
    path: str | Path,
    n_legs: int,
    env: Environment | None = None,
    mmsi: int | None = None,
    window: tuple[float | str | datetime | None, float | str | datetime | None] | None = None,
    fmt: AisFormat | None = None,
    max_speed_kn: float = DEFAULT_MAX_SPEED_KN,
    gap_s: float = DEFAULT_GAP_S,
    land_tolerance_m: float = DEFAULT_LAND_TOLERANCE_M,
) -> AisBaseline:
    """Read, clean and resample an AIS file into ``n_legs`` legs (see the module docstring).

    ``window`` = (start, end) as unix s, ISO text or datetimes (either may be
    ``None``) limits the voyage; by default it runs from the first to the last
    cleaned fix. ``env`` enables the on-land check.
    """
    path = Path(path)
    read = read_ais(path, mmsi=mmsi, fmt=fmt)
    cleaning = clean_track(read.fixes, env, max_speed_kn=max_speed_kn, land_tolerance_m=land_tolerance_m)
    if len(cleaning.track) < 2:
        counts = ", ".join(f"{v} {k}" for k, v in cleaning.dropped.items() if v) or "none"
        raise _fail(
            path,
            f"{len(cleaning.track)} valid fix(es) left of {len(read.fixes)} after cleaning "
            f"(dropped: {counts})",
        )
    start, end = window or (None, None)
    t_first, t_last = float(cleaning.track.time_s[0]), float(cleaning.track.time_s[-1])
    lo = _window_seconds(start)
    hi = _window_seconds(end)
    lo = t_first if lo is None else lo
    hi = t_last if hi is None else hi
    try:
        voyage = resample_track(cleaning.track, n_legs, lo, hi)
    except MuteError as exc:
        raise _fail(path, str(exc)) from None
    if env is not None:
        dry, total = _dry_samples(voyage, env)
        if dry > MAX_DRY_FRACTION * total:
            raise _fail(
                path,
                f"the track between its {len(cleaning.track)} valid fix(es) crosses land ({dry} of {total} "
                "samples of the resampled voyage): the fixes are too far apart to follow the ship",
            )
    gaps = tuple(
        g for g in find_gaps(cleaning.track, gap_s) if g.end_s + t_first > lo and g.start_s + t_first < hi
    )
    dropped = ", ".join(f"{k} {v}" for k, v in cleaning.dropped.items() if v) or "none"
    notes = {
        **voyage.notes,
        "source": str(path),
        "format": read.format,
        "mmsi": str(read.mmsi),
        "fixes": f"{len(cleaning.track)} kept of {len(read.fixes)}",
        "dropped": dropped,
        "gaps": "; ".join(g.describe() for g in gaps) or "none",
    }
    voyage = Voyage(voyage.times_s, voyage.xy_m, voyage.speeds_kn, voyage.label, False, notes)
    return AisBaseline(read, cleaning, gaps, voyage, (lo, hi))


ENDPOINT_TOLERANCE_NM = 0.5
"""How far (NM) a scenario's departure/destination may lie from the AIS track's first/last fix."""


def ais_baseline_voyage(scenario: Scenario, env: Environment) -> Voyage:
    """The scenario's AIS baseline: ``baseline.ais_file`` cleaned and resampled to ``voyage.n_legs`` legs.

    The scenario must describe the recorded voyage: ``voyage.eta_h`` equal to
    the track's duration (within half a leg or 60 s) and departure/destination
    within :data:`ENDPOINT_TOLERANCE_NM` of the first/last fix; otherwise a
    :class:`MuteError` says which values to use.
    """
    if not scenario.baseline.ais_file:
        raise MuteError("baseline.ais_file: required for baseline kind 'ais'")
    path = scenario.resolve(scenario.baseline.ais_file)
    result = load_ais_baseline(path, scenario.voyage.n_legs, env=env, mmsi=scenario.baseline.mmsi)
    eta_h = scenario.voyage.eta_h
    tolerance_s = max(60.0, 0.5 * eta_h * 3600.0 / scenario.voyage.n_legs)
    if abs(result.eta_h - eta_h) * 3600.0 > tolerance_s:
        raise _fail(
            path,
            f"track lasts {result.eta_h:.4f} h but voyage.eta_h is {eta_h} h; set voyage.eta_h to "
            f"{result.eta_h:.4f}",
        )
    for name, point, xy in (
        ("departure", scenario.voyage.departure, result.voyage.xy_m[0]),
        ("destination", scenario.voyage.destination, result.voyage.xy_m[-1]),
    ):
        px, py = lonlat_to_utm(point.lon, point.lat)
        off_nm = math.hypot(float(px) - xy[0], float(py) - xy[1]) / METRES_PER_NM
        if off_nm > ENDPOINT_TOLERANCE_NM:
            lat, lon = utm_to_latlon(*xy)
            which = "first" if name == "departure" else "last"
            raise _fail(
                path,
                f"voyage.{name} is {off_nm:.2f} NM from the track's {which} fix "
                f"({float(lat):.6f} N, {float(lon):.6f} E)",
            )
    return result.voyage


# ------------------------------------------------------------ several vessels at once
STATIC_COLUMN_ALIASES: dict[str, tuple[str, ...]] = {
    "ais_type": ("vesseltype", "shiptype", "aistype", "shiptypecode", "aisshiptype"),
    "length_m": ("length", "lengthm", "shiplength", "loa"),
    "name": ("vesselname", "shipname", "name"),
}
"""Optional CSV columns (names normalised as for the position columns): AIS ship type id, length (m), name."""


@dataclass(frozen=True)
class VesselStatic:
    """What AIS says about a vessel besides its positions (type 5, 19, 24 messages or CSV columns)."""

    mmsi: int
    name: str = ""
    ais_type: int | None = None
    """AIS ship type id 0-99; None when not given (or 0, 'not available')."""
    length_m: float | None = None
    """Length overall (m): to_bow + to_stern; None when not given."""


def _merge_static(statics: dict[int, VesselStatic], mmsi: int, **values: object) -> None:
    old = statics.get(mmsi, VesselStatic(mmsi))
    kept = {k: v for k, v in values.items() if v not in (None, "") and getattr(old, k) in (None, "")}
    if kept:
        statics[mmsi] = VesselStatic(**{**old.__dict__, **kept})
    elif mmsi not in statics:
        statics[mmsi] = old


def _add_static(statics: dict[int, VesselStatic], mmsi: int, msg: object) -> None:
    """Ship type and length from a decoded type 5, 19 or 24 message (0 = not available)."""
    kind = getattr(msg, "ship_type", None)
    try:
        ais_type = int(kind) if kind is not None else None
    except (TypeError, ValueError):
        ais_type = None
    if ais_type is not None and not 1 <= ais_type <= 99:
        ais_type = None
    bow, stern = getattr(msg, "to_bow", None), getattr(msg, "to_stern", None)
    try:
        length = float(bow) + float(stern) if bow and stern else None
    except (TypeError, ValueError):
        length = None
    name = str(getattr(msg, "shipname", "") or "").strip(" @")
    _merge_static(statics, mmsi, ais_type=ais_type, length_m=length, name=name)


def _csv_statics(table: object, mmsi: NDArray[np.int64], statics: dict[int, VesselStatic]) -> None:
    import pandas as pd

    assert isinstance(table, pd.DataFrame)
    by_norm = {_normalise(str(c)): str(c) for c in table.columns}
    cols = {
        k: next((by_norm[a] for a in names if a in by_norm), None)
        for k, names in STATIC_COLUMN_ALIASES.items()
    }
    if not any(cols.values()):
        return
    kind = (
        pd.to_numeric(table[cols["ais_type"]], errors="coerce").to_numpy(float) if cols["ais_type"] else None
    )
    length = (
        pd.to_numeric(table[cols["length_m"]], errors="coerce").to_numpy(float) if cols["length_m"] else None
    )
    name = table[cols["name"]].astype(str).to_numpy() if cols["name"] else None
    for i, m in enumerate(mmsi):
        t = kind[i] if kind is not None else np.nan
        n = length[i] if length is not None else np.nan
        _merge_static(
            statics,
            int(m),
            ais_type=int(t) if np.isfinite(t) and 1 <= t <= 99 and t == int(t) else None,
            length_m=float(n) if np.isfinite(n) and 0 < n < 1000 else None,
            name=str(name[i]).strip() if name is not None and str(name[i]) != "nan" else "",
        )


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


def read_ais_fleet(path: str | Path, fmt: AisFormat | None = None) -> AisFleet:
    """Read every vessel of an AIS CSV or NMEA file (see the module docstring), with its static data."""
    path = Path(path)
    text = _read_text(path)
    fmt = fmt or sniff_format(text)
    statics: dict[int, VesselStatic] = {}
    skipped: dict[str, int] = {}
    types: dict[int, int] = {}
    if fmt == "csv":
        fixes = read_ais_csv(path, text, statics=statics)
    elif fmt == "nmea":
        fixes, skipped, types, _ = read_ais_nmea(path, text, statics=statics)
    else:
        raise MuteError(f"unknown AIS format {fmt!r}; use 'csv' or 'nmea'")
    if len(fixes) == 0:
        raise _fail(path, "no AIS position reports (types 1, 2, 3, 18, 19) found")
    return AisFleet(path, fmt, fixes, statics, skipped, types)
