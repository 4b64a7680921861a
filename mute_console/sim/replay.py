"""A twin recording as arrays (:class:`Recording`) and its exposure replayed headlessly.

:func:`mute_console.io.mcap_reader.load_recording` reads an MCAP file into a
:class:`Recording`: the ship track, the whale tracks, the logged levels and
the run metadata, with ``truncated`` and ``problem`` saying what a damaged
file still gave.

:func:`replay_exposure` recomputes, from the recorded ship positions and
source levels and the recorded whale positions and depths, every whale's
received band levels with a :class:`TransmissionLossField` (by default the
one named in the recording), their broadband level, SEL and J_s with
:mod:`mute_console.acoustics.metrics`, and reports the mismatches against the
logged values.

Sample durations: the twin's steps are contiguous and each whale sample is
the midpoint of its step (the planner's midpoint rule), so the durations are
rebuilt exactly from the sample times, starting at departure. Samples that do
not fit that (decimated, or from another source) stand for the gap since the
sample before (the first one for the gap to the second, unless its logged
cumulative SEL is ``-inf``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics import metrics
from mute_console.errors import MuteError

DEFAULT_TOLERANCE_DB = 0.1
"""Largest SEL / level difference (dB) that still counts as a match."""


@dataclass(frozen=True)
class Recording:
    """What a recording holds, as arrays (times s from departure, positions UTM 10N m)."""

    path: Path
    metadata: dict[str, dict[str, str]]
    """The last MCAP metadata record of each name (``mute``, ``mute.scenario``, ``mute.summary``...)."""
    plan_summaries: list[dict[str, Any]]
    """Every plan the run set, in order: ``{"t_s": ..., "summary": {...}}`` (``mute plan --json`` layout)."""
    message_counts: dict[str, int]
    """Messages recovered per topic."""
    schemas: dict[str, str]
    """Topic -> ROS 2 type of its schema."""
    complete: bool
    """True when the file ends with a valid footer (the recorder closed it)."""
    truncated: bool
    """True when reading stopped at damage (missing end, a cut or corrupt record)."""
    problem: str | None
    """What is wrong with the file (None for a clean one)."""
    ship_times_s: NDArray[np.float64]
    ship_xy_m: NDArray[np.float64]
    """(n_ship, 2) UTM 10N (m)."""
    ship_lat: NDArray[np.float64]
    ship_lon: NDArray[np.float64]
    ship_heading_deg: NDArray[np.float64]
    ship_speed_kn: NDArray[np.float64]
    ship_source_band_db: NDArray[np.float64]
    """(n_ship, n_band) band source levels (dB re 1 uPa m); NaN rows where none was recorded."""
    whale_ids: tuple[str, ...]
    times_s: NDArray[np.float64]
    """Whale sample times (s), (n_t,)."""
    whale_xy_m: NDArray[np.float64]
    """(n_whale, n_t, 2) UTM 10N (m); NaN where a whale is absent."""
    whale_depth_m: NDArray[np.float64]
    """(n_whale, n_t) depth (m)."""
    received_db: NDArray[np.float64]
    """Logged broadband received level (dB re 1 uPa), (n_whale, n_t)."""
    received_band_db: NDArray[np.float64]
    """Logged band received levels (dB re 1 uPa), (n_whale, n_t, n_band); NaN where not recorded."""
    cumulative_sel_db: NDArray[np.float64]
    """Logged SEL since departure (dB re 1 uPa^2 h), (n_whale, n_t)."""
    routes: list[tuple[float, NDArray[np.float64], NDArray[np.float64]]] = field(default_factory=list)
    """Each ``/planner/route``: (stamp s, pose times s (k,), UTM positions (k, 2))."""
    enu_origin_utm_m: tuple[float, float] = (0.0, 0.0)

    @property
    def n_whales(self) -> int:
        return len(self.whale_ids)

    @property
    def propagation(self) -> str | None:
        """Name of the TL field the run used (``analytic``, ``bellhop``...), if recorded."""
        return self.metadata.get("mute", {}).get("propagation")

    @property
    def scenario(self) -> dict[str, Any] | None:
        """The run's scenario as a dict (from the ``mute.scenario`` record), if recorded."""
        text = self.metadata.get("mute.scenario", {}).get("scenario_json")
        if not text:
            return None
        try:
            value = json.loads(text)
        except ValueError:
            return None  # damaged or foreign metadata: treated as not recorded
        return value if isinstance(value, dict) else None

    @property
    def final_sel_db(self) -> NDArray[np.float64]:
        """Logged SEL per whale at the last sample where it is known (dB re 1 uPa^2 h)."""
        out = np.full(self.n_whales, -np.inf)
        for w in range(self.n_whales):
            known = np.flatnonzero(~np.isnan(self.cumulative_sel_db[w]))
            if known.size:
                out[w] = self.cumulative_sel_db[w, known[-1]]
        return out

    def summary(self) -> dict[str, Any]:
        """A short JSON-able description of the recording."""
        return {
            "path": str(self.path),
            "complete": self.complete,
            "truncated": self.truncated,
            "problem": self.problem,
            "messages": int(sum(self.message_counts.values())),
            "message_counts": dict(self.message_counts),
            "whales": list(self.whale_ids),
            "samples": int(self.times_s.size),
            "start_t_s": float(self.times_s[0]) if self.times_s.size else None,
            "end_t_s": float(self.times_s[-1]) if self.times_s.size else None,
            "propagation": self.propagation,
        }


# ---------------------------------------------------------------- replaying
@dataclass(frozen=True)
class ReplayResult:
    """Recomputed exposure of a recording against its logged values."""

    recording: Recording
    field_name: str
    weighting: str
    dt_s: NDArray[np.float64]
    """Duration each whale sample stands for (s), (n_t,)."""
    integration: str
    """How the sample durations were found: ``midpoint`` (contiguous steps) or ``backward`` (gaps)."""
    received_band_db: NDArray[np.float64]
    """Recomputed band levels (dB re 1 uPa), (n_whale, n_t, n_band)."""
    received_db: NDArray[np.float64]
    """Recomputed broadband levels (dB re 1 uPa), (n_whale, n_t)."""
    sel_db: NDArray[np.float64]
    """Recomputed SEL per whale (dB re 1 uPa^2 h)."""
    sel_from_logged_levels_db: NDArray[np.float64]
    """SEL integrated from the logged broadband levels (dB re 1 uPa^2 h)."""
    logged_sel_db: NDArray[np.float64]
    """Logged cumulative SEL at the end of the recording (dB re 1 uPa^2 h)."""
    tolerance_db: float
    mismatches: list[str]

    @property
    def j_s_db(self) -> float:
        """Recomputed J_s: mean SEL over whales (dB re 1 uPa^2 h)."""
        return float(metrics.mean_sel_db(self.sel_db))

    @property
    def logged_j_s_db(self) -> float:
        return float(metrics.mean_sel_db(self.logged_sel_db))

    @property
    def ok(self) -> bool:
        return not self.mismatches

    def summary(self) -> dict[str, Any]:
        """The ``mute replay --json`` document."""
        rec = self.recording
        rx_diff = _max_abs_diff(self.received_db, rec.received_db, axis=1)
        whales = [
            {
                "id": wid,
                "sel_logged_db": float(self.logged_sel_db[w]),
                "sel_recomputed_db": float(self.sel_db[w]),
                "sel_from_logged_levels_db": float(self.sel_from_logged_levels_db[w]),
                "delta_db": float(self.sel_db[w] - self.logged_sel_db[w]),
                "max_received_db": float(np.nanmax(self.received_db[w])) if self.received_db.size else None,
                "received_max_abs_diff_db": float(rx_diff[w]),
            }
            for w, wid in enumerate(rec.whale_ids)
        ]
        planned = _planned_sel(rec)
        out: dict[str, Any] = {
            "recording": rec.summary(),
            "scenario": (rec.scenario or {}).get("name") or rec.metadata.get("mute.scenario", {}).get("name"),
            "voyage": rec.metadata.get("mute", {}).get("voyage")
            or ("optimal" if rec.plan_summaries else None),
            "propagation_logged": rec.propagation,
            "propagation_used": self.field_name,
            "weighting": self.weighting,
            "samples": int(rec.times_s.size),
            "duration_h": float(self.dt_s.sum() / 3600.0),
            "integration": self.integration,
            "track_nm": _track_nm(rec.ship_xy_m),
            "whales": whales,
            "j_s_db": {
                "logged": self.logged_j_s_db,
                "recomputed": self.j_s_db,
                "delta_db": self.j_s_db - self.logged_j_s_db,
            },
            "tolerance_db": self.tolerance_db,
            "mismatches": list(self.mismatches),
            "ok": self.ok,
            "truncated": rec.truncated,
        }
        if planned is not None:
            out["planned"] = planned
        return out


def _max_abs_diff(a: NDArray[np.float64], b: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    d = np.abs(a - b)
    d = np.where(np.isfinite(d), d, np.where(np.isnan(d), np.nan, 0.0))  # inf - inf: equal (-inf levels)
    with np.errstate(all="ignore"):
        out = np.nanmax(np.where(np.isnan(d), -np.inf, d), axis=axis)
    return np.where(np.isneginf(out), 0.0, out)


def _track_nm(xy: NDArray[np.float64]) -> float:
    from mute_console.data.geo import METRES_PER_NM, polyline_length_m

    if len(xy) < 2:
        return 0.0
    return polyline_length_m(xy) / METRES_PER_NM


def _planned_sel(rec: Recording) -> dict[str, Any] | None:
    """What the run's first plan predicted for the recorded voyage (``optimal`` unless told otherwise)."""
    if not rec.plan_summaries:
        return None
    summary = rec.plan_summaries[0]["summary"]
    which = rec.metadata.get("mute", {}).get("voyage") or "optimal"
    if which not in ("optimal", "baseline") or not isinstance(summary.get(which), dict):
        return None
    per_whale = summary.get("per_whale_sel_db", {})
    per_whale = per_whale if isinstance(per_whale, dict) else {}

    def number(value: Any) -> float | None:  # recorded plan values as written, anything else unknown
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        return float(value) if ok else None

    return {
        "voyage": which,
        "j_s_db": number(summary[which].get("j_s_db")),
        "per_whale_sel_db": {
            str(k): number(v.get(which)) if isinstance(v, dict) else None for k, v in per_whale.items()
        },
    }


def sample_durations_s(
    times_s: NDArray[np.float64], start_s: float | None = 0.0, first_counts: bool = True
) -> tuple[NDArray[np.float64], str]:
    """Duration each sample stands for (s), and the rule used (see the module doc).

    ``midpoint``: the samples are the midpoints of contiguous steps from
    ``start_s`` (the twin's rule), so step ``i`` ends at ``2 t_i - (its start)``.
    When that does not fit (decimated or other samples), ``backward``: each
    sample stands for the gap since the one before.
    """
    t = np.asarray(times_s, dtype=float)
    if t.size == 0:
        return t, "none"
    if start_s is not None and t[0] > start_s:
        dt = np.empty_like(t)
        edge = float(start_s)
        for i, ti in enumerate(t):
            dt[i] = 2.0 * (ti - edge)
            edge += dt[i]
        if np.all(dt > 1e-6):
            return dt, "midpoint"
    if t.size == 1:
        return np.zeros(1), "backward"
    dt = np.diff(t, prepend=t[0])
    dt[0] = (t[1] - t[0]) if first_counts else 0.0
    return dt, "backward"


def _ship_at(rec: Recording, times_s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ship position (UTM m, (n_t, 2)) and band source level (n_t, n_band) at the whale sample times.

    The ship sample at the same time when there is one; else the position
    interpolated in time and the last source level recorded before.
    """
    st = rec.ship_times_s
    if st.size == 0:
        raise MuteError(f"{rec.path} holds whale samples but no /ship/fix: cannot recompute the exposure")
    band = rec.ship_source_band_db
    have = ~np.isnan(band).any(axis=1) if band.size else np.zeros(st.size, bool)
    if not have.any():
        raise MuteError(f"{rec.path} holds no /ship/source_level: cannot recompute the exposure")
    x = np.interp(times_s, st, rec.ship_xy_m[:, 0])
    y = np.interp(times_s, st, rec.ship_xy_m[:, 1])
    idx_have = np.flatnonzero(have)
    pos = np.searchsorted(st[idx_have], times_s + 1e-6, side="right") - 1
    pos = np.clip(pos, 0, idx_have.size - 1)
    return np.column_stack([x, y]), band[idx_have[pos]]


def replay_exposure(
    rec: Recording,
    field: Any | None = None,
    tolerance_db: float = DEFAULT_TOLERANCE_DB,
    weighting: str | None = None,
) -> ReplayResult:
    """Recompute the recording's received levels, SEL and J_s; compare with the logged ones.

    ``field`` is a :class:`~mute_console.acoustics.tl_field.TransmissionLossField`;
    None uses the one the recording names (``propagation`` metadata) at the
    scenario's source depth. ``weighting`` defaults to the scenario's.
    """
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.acoustics.weighting import Weighting, weighting_db

    if rec.times_s.size == 0 or rec.n_whales == 0:
        raise MuteError(f"{rec.path} holds no whale samples: nothing to replay")
    env = (rec.scenario or {}).get("environment", {})
    env = env if isinstance(env, dict) else {}
    depth = env.get("source_depth_m", 6.0)
    depth = float(depth) if isinstance(depth, int | float) and 0 < depth <= 30 else 6.0
    if field is None:
        name = rec.propagation
        if not name:
            raise MuteError(
                f"{rec.path} does not say which TL field it used; pass one (--tl analytic|bellhop)"
            )
        try:
            field = field_by_name(name, depth)
        except MuteError as exc:
            raise MuteError(f"{rec.path}: metadata mute.propagation: {exc}") from None
    weighting = weighting or str(env.get("weighting", "none"))
    if weighting not in get_args(Weighting):
        raise MuteError(f"{rec.path}: metadata mute.scenario: unknown weighting {weighting[:40]!r}")

    ship_xy, source = _ship_at(rec, rec.times_s)
    n_band = len(field.bands)
    if source.shape[1] != n_band:
        raise MuteError(
            f"the recording's source levels have {source.shape[1]} bands but the {field.name} field has "
            f"{n_band}: replay with the field the run used"
        )
    present = ~np.isnan(rec.whale_xy_m[..., 0])
    wxy = np.where(present[..., None], rec.whale_xy_m, ship_xy[None, :, :] + 1.0)
    wz = np.where(present, rec.whale_depth_m, 1.0)
    tl = field.tl_db(ship_xy[None, :, :], wxy, wz)
    band = source[None, :, :] - tl + weighting_db(weighting, field.bands.centre_hz)
    band = np.where(present[..., None], band, -np.inf)
    broadband = metrics.broadband_db(band)

    first_counts = bool(np.any(np.isfinite(rec.cumulative_sel_db[:, 0])))
    start = float(rec.routes[0][1][0]) if rec.routes and rec.routes[0][1].size else 0.0
    dt, rule = sample_durations_s(rec.times_s, start, first_counts)
    sel = metrics.sel_db(broadband, dt[None, :])
    logged_levels = np.where(np.isnan(rec.received_db), -np.inf, rec.received_db)
    sel_logged_levels = metrics.sel_db(logged_levels, dt[None, :])
    logged_sel = rec.final_sel_db

    mismatches: list[str] = []
    for w, wid in enumerate(rec.whale_ids):
        d = float(sel[w] - logged_sel[w]) if np.isfinite(sel[w]) or np.isfinite(logged_sel[w]) else 0.0
        if not math.isfinite(d) or abs(d) > tolerance_db:
            mismatches.append(
                f"{wid}: recomputed SEL {sel[w]:.2f} vs logged {logged_sel[w]:.2f} dB re 1 uPa^2 h "
                f"({d:+.2f} dB)"
            )
    rx_diff = _max_abs_diff(np.where(present, broadband, np.nan), rec.received_db, axis=1)
    for w, wid in enumerate(rec.whale_ids):
        if rx_diff[w] > tolerance_db:
            mismatches.append(
                f"{wid}: recomputed received level differs from logged by up to {rx_diff[w]:.2f} dB"
            )
    return ReplayResult(
        recording=rec,
        field_name=field.name,
        weighting=weighting,
        dt_s=dt,
        integration=rule,
        received_band_db=band,
        received_db=broadband,
        sel_db=sel,
        sel_from_logged_levels_db=sel_logged_levels,
        logged_sel_db=logged_sel,
        tolerance_db=float(tolerance_db),
        mismatches=mismatches,
    )


def metadata_value(rec: Recording, record: str, key: str, default: Any = None) -> Any:
    """A JSON-decoded metadata value (strings that are not JSON come back as they are)."""
    text = rec.metadata.get(record, {}).get(key)
    if text is None:
        return default
    try:
        return json.loads(text)
    except ValueError:
        return text


def describe_recovery(rec: Recording) -> str:
    """One line on what a damaged recording still gave."""
    counts: Mapping[str, int] = rec.message_counts
    end = f"{rec.times_s[-1] / 3600.0:.2f} h" if rec.times_s.size else "no whale sample"
    return (
        f"{rec.path}: {rec.problem or 'incomplete file'}; recovered {sum(counts.values())} messages, "
        f"{rec.times_s.size} whale samples up to t = {end}"
    )
