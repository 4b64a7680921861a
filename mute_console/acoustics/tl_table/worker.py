"""One source in, one result out: the unit of work of the precompute pipeline.

:func:`compute_source` runs :func:`band_transmission_loss` on every radial of
one source. It needs no data files (the radial environments travel with the
task), so it runs unchanged in a local process pool, in-process, or on a Dask
worker on another machine. A radial whose model run raises is run once more;
if it fails again its TL stays NaN, its status is ``failed`` and the error
text goes into the result's message. Nothing is written to disk here: the
pipeline's main process writes every part file, so no two processes ever write
the same file. A task may carry bands already computed (``reused_codes``, e.g. the
ray bands of an existing table when only a hybrid model's low bands change):
those are copied and only the other bands are run.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass

import numpy as np

from mute_console.acoustics.bands import BandSet
from mute_console.acoustics.propagation import band_transmission_loss, get_model
from mute_console.acoustics.tl_table.geometry import Radial
from mute_console.acoustics.tl_table.records import (
    RADIAL_FAILED,
    RADIAL_NO_WATER,
    RADIAL_OK,
    RADIAL_RETRIED,
    SOURCE_FAILED,
    SOURCE_OK,
    SOURCE_RETRIED,
    SourceResult,
    quantise_tl,
)
from mute_console.acoustics.tl_table.settings import TLTableSettings

MAX_ATTEMPTS = 2
"""Model runs per radial before it is recorded as failed (one retry)."""


@dataclass(frozen=True)
class SourceTask:
    """Everything a worker needs for one source (no data files)."""

    index: int
    content_hash: str
    settings: TLTableSettings
    radials: tuple[Radial, ...]
    reused_codes: np.ndarray | None = None
    """int16 codes ``[radial, band, depth, range]`` whose ``reused_bands`` are copied, not computed."""
    reused_bands: tuple[int, ...] = ()
    """Indices into the settings' bands taken from ``reused_codes``; the rest must be contiguous."""


def compute_source(task: SourceTask) -> SourceResult:
    """Run the model on every radial of ``task``, retrying a failed radial once; model errors are recorded."""
    t0 = time.perf_counter()
    s = task.settings
    all_bands = s.bands
    compute = np.array([b for b in range(len(all_bands)) if b not in set(task.reused_bands)], dtype=int)
    bands = BandSet(index=all_bands.index[compute])
    ranges = s.ranges_m()
    depths = np.asarray(s.depths_m, dtype=float)
    model = get_model(s.model, **s.model_options_dict)
    tl = np.full((len(task.radials), len(bands), depths.size, ranges.size), np.nan)
    status = np.full(len(task.radials), RADIAL_OK, dtype=np.int8)
    errors: list[str] = []
    for i, radial in enumerate(task.radials):
        if radial.env is None:
            status[i] = RADIAL_NO_WATER
            continue
        if compute.size == 0:
            continue
        for attempt in range(1, MAX_ATTEMPTS + 1):
            try:
                tl[i] = band_transmission_loss(
                    model,
                    radial.env,
                    bands,
                    ranges,
                    depths,
                    mode=s.mode,  # type: ignore[arg-type]
                    frequencies_per_band=s.frequencies_per_band,
                    absorption=s.absorption,  # type: ignore[arg-type]
                )
            except Exception as exc:
                if attempt == MAX_ATTEMPTS:
                    status[i] = RADIAL_FAILED
                    tl[i] = np.nan
                    text = " | ".join(line.strip() for line in str(exc).splitlines() if line.strip())
                    errors.append(f"bearing {radial.bearing_deg:g} deg: {type(exc).__name__}: {text}")
                continue
            if attempt > 1:
                status[i] = RADIAL_RETRIED
            break
    if np.any(status == RADIAL_FAILED):
        source_status = SOURCE_FAILED
    elif np.any(status == RADIAL_RETRIED):
        source_status = SOURCE_RETRIED
    else:
        source_status = SOURCE_OK
    codes = quantise_tl(tl, s.tl_quantum_db)
    if task.reused_bands:
        if task.reused_codes is None:
            raise ValueError("a task with reused bands needs their codes")
        full = np.array(task.reused_codes, dtype=np.int16, copy=True)
        full[:, compute] = codes
        codes = full
    return SourceResult(
        index=task.index,
        content_hash=task.content_hash,
        tl=codes,
        radial_status=status,
        status=source_status,
        message="; ".join(errors),
        compute_s=time.perf_counter() - t0,
        worker=f"{platform.node()}:{os.getpid()}",
    )
