"""AIS files: CSV or raw NMEA position reports read into :mod:`mute_console.data.ais_fixes`' types.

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

:func:`load_ais_baseline` reads a file and turns one vessel into a baseline
voyage with :func:`mute_console.planning.ais_baseline.ais_baseline`.
"""

from __future__ import annotations

import io
import math
import re
import warnings
from collections import Counter
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mute_console.data.ais_cleaning import DEFAULT_GAP_S, DEFAULT_LAND_TOLERANCE_M, DEFAULT_MAX_SPEED_KN
from mute_console.data.ais_fixes import AisFixes, AisFleet, AisFormat, AisRead, VesselStatic, ais_file_error
from mute_console.errors import MuteError
from mute_console.planning.ais_baseline import AisBaseline, ais_baseline

if TYPE_CHECKING:
    from mute_console.data.environment import Environment


POSITION_TYPES: frozenset[int] = frozenset({1, 2, 3, 18, 19})
"""AIS message types that carry a position report."""

SOG_NOT_AVAILABLE_KN = 102.3
COG_NOT_AVAILABLE_DEG = 360.0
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
STATIC_COLUMN_ALIASES: dict[str, tuple[str, ...]] = {
    "ais_type": ("vesseltype", "shiptype", "aistype", "shiptypecode", "aisshiptype"),
    "length_m": ("length", "lengthm", "shiplength", "loa"),
    "name": ("vesselname", "shipname", "name"),
}
"""Optional CSV columns (names normalised as for the position columns): AIS ship type id, length (m), name."""


# ------------------------------------------------------------------ small helpers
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


def _read_text(path: Path) -> str:
    if not path.exists():
        raise MuteError(f"AIS file not found: {path}")
    if not path.is_file():
        raise ais_file_error(path, "not a regular file")
    data = path.read_bytes()
    if not data.strip():
        raise ais_file_error(path, "file is empty")
    if b"\x00" in data[:65536]:
        raise ais_file_error(path, "binary data, not a CSV or NMEA text file")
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
        raise ais_file_error(path, "no header or data rows (only comments or blank lines)")
    header_line = lines[0][1]
    sep = max((",", ";", "\t", "|"), key=header_line.count)
    body = "\n".join(line for _, line in lines)
    try:
        header = pd.read_csv(io.StringIO(body), sep=sep, nrows=0, skipinitialspace=True)
        columns, missing = _find_columns(list(header.columns))
        if missing:
            accepted = "; ".join(f"{c}: {', '.join(_COLUMN_ALIASES[c][:4])}" for c in missing)
            raise ais_file_error(path, f"missing column(s) {', '.join(missing)} (accepted names {accepted})")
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
        raise ais_file_error(path, f"malformed CSV: {first}") from None
    if table.empty:
        raise ais_file_error(path, "header but no data rows")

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
    from pyais.messages import AISSentence, MessageType1, MessageType18, MessageType19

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
        # types 2 and 3 are subclasses of MessageType1
        if kind not in POSITION_TYPES or not isinstance(msg, MessageType1 | MessageType18 | MessageType19):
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
        raise ais_file_error(path, "no AIVDM/AIVDO sentences found (corrupt file, or not NMEA)")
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
            raise ais_file_error(path, f"no fixes for MMSI {mmsi} (MMSIs in the file: {listed})")
        return fixes.take(mask), int(np.count_nonzero(~mask))
    if len(present) > 1:
        listed = ", ".join(map(str, present[:8])) + (" ..." if len(present) > 8 else "")
        raise ais_file_error(path, f"holds {len(present)} vessels (MMSI {listed}); choose one with mmsi=")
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
        raise ais_file_error(path, "no AIS position reports (types 1, 2, 3, 18, 19) found")
    fixes, others = _select_vessel(path, fixes, mmsi)
    if others:
        skipped = {**skipped, "other mmsi": others}
    return AisRead(path, fmt, fixes, skipped, types, names)


# ------------------------------------------------------------ several vessels at once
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
        raise ais_file_error(path, "no AIS position reports (types 1, 2, 3, 18, 19) found")
    return AisFleet(path, fmt, fixes, statics, skipped, types)


# ------------------------------------------------------------------ baseline voyage
def _window_seconds(value: float | str | datetime | None) -> float | None:
    if value is None or isinstance(value, (int, float)):
        return None if value is None else float(value)
    if isinstance(value, datetime):
        return (value if value.tzinfo else value.replace(tzinfo=UTC)).timestamp()
    parsed = parse_time(value)
    if parsed is None:
        raise MuteError(f"unreadable AIS window time {value!r}; use ISO 8601 or unix seconds")
    return parsed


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
    read = read_ais(path, mmsi=mmsi, fmt=fmt)
    start, end = window or (None, None)
    return ais_baseline(
        read, n_legs, env, (_window_seconds(start), _window_seconds(end)),
        max_speed_kn=max_speed_kn, gap_s=gap_s, land_tolerance_m=land_tolerance_m,
    )  # fmt: skip
