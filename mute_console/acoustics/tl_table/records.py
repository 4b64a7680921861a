"""What one source's result holds and what the stored codes mean.

The worker (:mod:`.worker`) fills a :class:`SourceResult`; the store
(:mod:`.store`) writes it to a part file and into the assembled table. TL is
stored as int16 codes of ``tl_quantum_db`` (dB): :func:`quantise_tl` and
:func:`dequantise_tl` convert, :data:`TL_FILL` marks no water (NaN) and
:data:`TL_NO_FIELD` water the model gave no field (+inf). The status codes say
how each radial's and each source's model runs went.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

TL_FILL = np.int16(-32768)
"""Stored code of NaN TL (no water)."""
TL_NO_FIELD = np.int16(32767)
"""Stored code of +inf TL (water, zero field)."""

RADIAL_OK, RADIAL_RETRIED, RADIAL_FAILED, RADIAL_NO_WATER = 0, 1, 2, 3
RADIAL_STATUS: dict[int, str] = {
    RADIAL_OK: "ok",
    RADIAL_RETRIED: "ok_after_retry",
    RADIAL_FAILED: "failed",
    RADIAL_NO_WATER: "no_water",
}
"""Codes of ``radial_status``."""

SOURCE_OK, SOURCE_RETRIED, SOURCE_FAILED = 0, 1, 2
SOURCE_STATUS: dict[int, str] = {SOURCE_OK: "ok", SOURCE_RETRIED: "ok_after_retry", SOURCE_FAILED: "failed"}
"""Codes of ``source_status``: failed = at least one radial failed twice (its TL is NaN)."""


@dataclass(frozen=True)
class SourceResult:
    """TL of one source, quantised: ``tl`` int16 ``[bearing, band, depth, range]`` (see :mod:`.store`)."""

    index: int
    content_hash: str
    tl: NDArray[np.int16]
    radial_status: NDArray[np.int8]
    status: int
    message: str
    compute_s: float
    worker: str


def quantise_tl(tl_db: NDArray[np.float64], quantum_db: float) -> NDArray[np.int16]:
    """TL (dB; NaN, +inf allowed) -> int16 codes: round(TL / quantum), NaN -> -32768, +inf -> 32767."""
    tl = np.asarray(tl_db, dtype=float)
    out = np.full(tl.shape, TL_FILL, dtype=np.int16)
    finite = np.isfinite(tl)
    out[finite] = np.clip(np.rint(tl[finite] / quantum_db), -32767, 32766).astype(np.int16)
    out[np.isposinf(tl)] = TL_NO_FIELD
    out[np.isneginf(tl)] = -32767
    return out


def dequantise_tl(codes: NDArray[np.int16], quantum_db: float) -> NDArray[np.float32]:
    """Inverse of :func:`quantise_tl` (dB, float32)."""
    raw = np.asarray(codes)
    out = raw.astype(np.float32) * np.float32(quantum_db)
    out[raw == TL_FILL] = np.nan
    out[raw == TL_NO_FIELD] = np.inf
    return out
