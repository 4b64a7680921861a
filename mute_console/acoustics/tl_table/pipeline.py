"""The precompute pipeline: sources -> workers -> part files -> one table.

:func:`precompute` runs every source of the settings through
:func:`~.worker.compute_source` on

* the calling process (``workers=1``),
* a local :class:`concurrent.futures.ProcessPoolExecutor` (``workers=N``,
  spawned processes; the default uses every CPU), or
* an existing Dask distributed cluster (``scheduler="tcp://host:port"`` or a
  ``distributed.Client``); the workers need this package installed but no
  data files, since each task carries its radial environments.

Every finished source is written by this (the main) process as one part file
in ``<out>.parts/`` (atomic: hidden temporary + fsync + rename). A rerun with
the same settings and inputs skips every source whose part file carries the
table's content hash, so a run killed at any moment (Ctrl-C, ``kill -9``)
resumes with no work lost but the sources in flight, and none done twice.
Sources are submitted most expensive first (sum of squared radial lengths),
which shortens the tail of the run. A radial whose model run fails is retried
once by the worker and then recorded as failed; a task lost to a dying worker
process is resubmitted up to twice more, then recorded as failed too. Failed
sources count as done (``retry_failed=True`` recomputes them). When every
source has a part, the parts are assembled into the table (:mod:`.store`) and
the part folder is removed, unless a source failed or ``keep_parts``.
A lock file stops two runs from sharing a part folder.

``reuse_from`` (:func:`reusable_bands`): with a hybrid model (``modes-bellhop``), the
ray bands of an existing table computed with the same settings and the hybrid's ray
model are copied into each source's task, and only the low bands are run.
"""

from __future__ import annotations

import fcntl
import json
import logging
import multiprocessing
import os
import shutil
import sys
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import netCDF4
import numpy as np
from tqdm import tqdm

from mute_console.acoustics.propagation import ModesBellhopModel, MultiBandPropagationModel, get_model
from mute_console.acoustics.propagation.hybrid import MODES_PREFIX
from mute_console.acoustics.tl_table.geometry import (
    Radial,
    radial_cost,
    radials_for_source,
    source_positions,
    ssp_arrays,
)
from mute_console.acoustics.tl_table.records import (
    RADIAL_FAILED,
    RADIAL_NO_WATER,
    SOURCE_FAILED,
    SOURCE_RETRIED,
    TL_FILL,
    SourceResult,
)
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS, TLTableSettings
from mute_console.acoustics.tl_table.store import (
    DEFAULT_TABLE_PATH,
    TLTable,
    assemble,
    content_hash,
    load_tl_table,
    machine_info,
    part_path,
    provenance,
    staleness,
    valid_part,
    write_part,
)
from mute_console.acoustics.tl_table.worker import SourceTask, compute_source
from mute_console.data.environment import Environment, load_environment
from mute_console.errors import MuteError
from mute_console.outputs import remove_partials

if TYPE_CHECKING:
    from distributed import Client

log = logging.getLogger(__name__)

TASK_ATTEMPTS = 3
"""Submissions of one source before a lost task (dead worker process) is recorded as failed."""


@dataclass
class PrecomputeReport:
    """What a :func:`precompute` run did (times in s, sizes in bytes)."""

    out: str
    parts_dir: str
    content_hash: str
    backend: str
    n_sources: int
    n_done_before: int
    n_computed: int
    n_failed: int
    n_retried: int
    assembled: bool
    up_to_date: bool
    elapsed_s: float
    compute_s_run: float
    mean_source_s: float
    file_size_bytes: int | None
    failed: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def parts_dir_for(out: Path) -> Path:
    """The work folder of ``out``'s part files: ``<out>.parts``."""
    return out.with_name(out.name + ".parts")


@contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    with open(folder / ".lock", "a+") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise MuteError(
                f"another `mute tl precompute` is using {folder}; wait for it or stop it"
            ) from None
        yield


def _table_hash(path: Path) -> tuple[str | None, bool]:
    """(content hash, has failed sources) of an existing table, (None, False) if unreadable."""
    try:
        with netCDF4.Dataset(path, "r") as nc:
            failed = bool(np.any(np.asarray(nc["source_status"][:]) == SOURCE_FAILED))
            return str(nc.getncattr("content_hash")), failed
    except (OSError, KeyError, AttributeError, IndexError):
        return None, False


def _lost_result(task: SourceTask, error: BaseException, attempts: int) -> SourceResult:
    """A failed result for a task whose worker died or raised outside the per-radial retry."""
    s = task.settings
    shape = (len(task.radials), len(s.bands), len(s.depths_m), s.ranges_m().size)
    status = np.array(
        [RADIAL_NO_WATER if r.env is None else RADIAL_FAILED for r in task.radials], dtype=np.int8
    )
    text = " | ".join(line.strip() for line in str(error).splitlines() if line.strip())
    return SourceResult(
        index=task.index,
        content_hash=task.content_hash,
        tl=np.full(shape, TL_FILL, dtype=np.int16),
        radial_status=status,
        status=SOURCE_FAILED,
        message=f"task lost after {attempts} attempt(s): {type(error).__name__}: {text}",
        compute_s=0.0,
        worker="",
    )


# ------------------------------------------------------------------ backends
def _run_serial(tasks: Sequence[SourceTask]) -> Iterator[SourceResult]:
    for task in tasks:
        yield compute_source(task)


def _terminate_pool(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's worker processes now (they are ours); queued tasks are cancelled."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)


def _exit_with_parent(parent_pid: int, period_s: float = 1.0) -> None:
    """Pool initializer: end this worker when the main process is gone (e.g. after ``kill -9``).

    Without it an orphaned worker waits on the task queue forever.
    """

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(period_s)
        os._exit(3)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _run_pool(tasks: Sequence[SourceTask], workers: int) -> Iterator[SourceResult]:
    """Local process pool; a pool broken by a dying worker is rebuilt and the lost tasks resubmitted."""
    attempts: dict[int, int] = {}
    queue = list(tasks)
    context = multiprocessing.get_context("spawn")
    while queue:
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_exit_with_parent, initargs=(os.getpid(),)
        )
        futures: dict[Future[SourceResult], SourceTask] = {}
        try:
            for task in queue:
                futures[pool.submit(compute_source, task)] = task
                attempts[task.index] = attempts.get(task.index, 0) + 1
            queue = []
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: futures[f].index):
                    task = futures[fut]
                    try:
                        yield fut.result()
                    except BrokenProcessPool as exc:
                        if attempts[task.index] < TASK_ATTEMPTS:
                            queue.append(task)
                        else:
                            yield _lost_result(task, exc, attempts[task.index])
                    except Exception as exc:
                        yield _lost_result(task, exc, attempts[task.index])
            pool.shutdown(wait=True)
        except BaseException:
            _terminate_pool(pool)
            raise
        if queue:
            log.warning("a worker process died; resubmitting %d source(s)", len(queue))
            _terminate_pool(pool)


def _dask_client(scheduler: str | Client) -> tuple[Client, bool]:
    """A connected client (a bad address fails before any work starts) and whether we own it."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(scheduler, timeout="30s"), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise MuteError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None


def _run_dask(tasks: Sequence[SourceTask], client: Client, own: bool) -> Iterator[SourceResult]:
    """An existing Dask cluster: one task per source, Dask retries a lost or raising task once."""
    from distributed import as_completed

    run = uuid.uuid4().hex[:8]
    futures = [
        client.submit(compute_source, t, key=f"tl-source-{t.index:05d}-{run}", pure=False, retries=1)
        for t in tasks
    ]
    by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
    try:
        for fut in as_completed(futures):
            try:
                result = fut.result()
            except Exception as exc:
                result = _lost_result(by_key[fut.key], exc, 2)  # Dask ran it once more (retries=1)
            fut.release()
            yield result
    finally:
        client.cancel([f for f in futures if not f.done()])
        if own:
            client.close()


# ------------------------------------------------------------------ reuse
def reusable_bands(settings: TLTableSettings, table: TLTable) -> tuple[int, ...]:
    """Indices of ``settings``' bands that ``table`` already holds, computed as ``settings`` would.

    ``settings`` must name the hybrid ``modes-bellhop`` model and ``table`` must
    have been computed with the hybrid's ray model (``bellhop-multiband``, the same
    options) and otherwise the very same settings: then its bands at and above the
    crossover are what the hybrid computes (a band's TL does not depend on the
    other bands run with it). Anything else is a :class:`MuteError` naming the
    difference.
    """
    model = get_model(settings.model, **settings.model_options_dict)
    if not isinstance(model, ModesBellhopModel):
        raise MuteError(f"reusing bands needs the hybrid model 'modes-bellhop', not {settings.model!r}")
    old = table.settings
    ray_options = tuple(
        (k, v) for k, v in settings.model_options if k != "crossover_hz" and not k.startswith(MODES_PREFIX)
    )
    expected = settings.with_changes(model="bellhop-multiband", model_options=ray_options)
    if old != expected:
        diff = [k for k in asdict(expected) if asdict(expected)[k] != asdict(old)[k]]
        raise MuteError(f"table {table.path} cannot lend its bands: its settings differ in {', '.join(diff)}")
    reason = staleness(old, table.content_hash, table.provenance, old)
    if reason:
        raise MuteError(f"table {table.path} cannot lend its bands: it is stale ({reason})")
    if np.any(table.source_status == SOURCE_FAILED):
        raise MuteError(f"table {table.path} has failed sources; its bands cannot be reused")
    return tuple(int(b) for b in np.flatnonzero(~model.low_band_mask(settings.bands)))


# ------------------------------------------------------------------ pipeline
def precompute(
    settings: TLTableSettings = DEFAULT_TL_SETTINGS,
    out: str | os.PathLike[str] | None = None,
    *,
    workers: int | None = None,
    scheduler: str | Client | None = None,
    progress: bool = True,
    retry_failed: bool = False,
    keep_parts: bool = False,
    force: bool = False,
    stop_after: int | None = None,
    env: Environment | None = None,
    reuse_from: str | os.PathLike[str] | None = None,
) -> PrecomputeReport:
    """Compute (or resume) the table for ``settings`` into ``out`` (default ``assets/tl_table.nc``).

    ``workers``: local processes (default: all CPUs; 1 = in this process).
    ``scheduler``: a Dask scheduler address or client (overrides ``workers``).
    ``progress``: tqdm bar on stderr. ``retry_failed``: recompute sources
    recorded as failed. ``keep_parts``: keep the part folder after assembly.
    ``force``: recompute even if ``out`` is already current. ``stop_after``:
    compute at most this many sources in this run, then stop (the table is
    assembled only once every source is done). ``reuse_from``: an existing table
    whose ray bands are copied (:func:`reusable_bands`); give it again on a resume.
    """
    t0 = time.perf_counter()
    try:  # an unknown model, a bad option or a mode the model cannot run fails here, not in every worker
        model = get_model(settings.model, **settings.model_options_dict)
    except TypeError as exc:
        raise MuteError(f"bad options for model {settings.model!r}: {exc}") from None
    if settings.mode == "image" and not isinstance(model, MultiBandPropagationModel):
        raise MuteError(
            f"band mode 'image' needs a model with a native band method (e.g. bellhop-multiband), "
            f"not {settings.model!r}; use --mode semicoherent"
        )
    out_path = Path(DEFAULT_TABLE_PATH if out is None else out)
    parts = parts_dir_for(out_path)
    env = env if env is not None else load_environment()
    hashed, info = provenance()
    chash = content_hash(settings, hashed)
    workers = max(1, int(workers or os.cpu_count() or 1))
    if isinstance(scheduler, str):
        backend = f"dask:{scheduler}"
    elif scheduler is not None:
        if scheduler.scheduler is None:
            raise MuteError("the Dask client is not connected to a scheduler")
        backend = f"dask:{scheduler.scheduler.address}"
    else:
        backend = "serial" if workers == 1 else f"processes:{workers}"

    def report(**kw: Any) -> PrecomputeReport:
        size = out_path.stat().st_size if out_path.is_file() else None
        base: dict[str, Any] = dict(
            out=str(out_path),
            parts_dir=str(parts),
            content_hash=chash,
            backend=backend,
            n_computed=0,
            n_failed=0,
            n_retried=0,
            assembled=False,
            up_to_date=False,
            compute_s_run=0.0,
            mean_source_s=float("nan"),
            file_size_bytes=size,
        )
        base.update(kw)
        return PrecomputeReport(elapsed_s=time.perf_counter() - t0, **base)

    sources = source_positions(env, settings)
    if not force and out_path.is_file():
        existing, has_failed = _table_hash(out_path)
        if existing == chash and not (retry_failed and has_failed):
            return report(n_sources=len(sources), n_done_before=len(sources), up_to_date=True)
    radials: list[tuple[Radial, ...]] = [tuple(radials_for_source(env, settings, s)) for s in sources]
    lender: TLTable | None = None
    reused: tuple[int, ...] = ()
    if reuse_from is not None:
        lender = load_tl_table(reuse_from, expected=None, on_stale="ignore")
        reused = reusable_bands(settings, lender)
        if lender.n_sources != len(sources):
            raise MuteError(
                f"table {lender.path} has {lender.n_sources} sources, these settings {len(sources)}"
            )
    parts.mkdir(parents=True, exist_ok=True)
    with _folder_lock(parts):
        removed = remove_partials(parts)
        if removed:
            log.info("removed %d temporary file(s) of an interrupted run", removed)
        done: set[int] = set()
        for i in range(len(sources)):
            part = valid_part(part_path(parts, i), i, chash)
            if part is not None and not (force or (retry_failed and part.status == SOURCE_FAILED)):
                done.add(i)
        n_done_before = len(done)
        todo = sorted(
            (i for i in range(len(sources)) if i not in done), key=lambda i: -radial_cost(list(radials[i]))
        )
        if stop_after is not None:
            todo = todo[: max(0, stop_after)]
        tasks = [
            SourceTask(
                i,
                chash,
                settings,
                radials[i],
                reused_codes=None if lender is None else lender.tl_codes(i),
                reused_bands=reused,
            )
            for i in todo
        ]
        n_computed = n_failed = n_retried = 0
        compute_s = 0.0
        failed: list[dict[str, Any]] = []
        if scheduler is not None:
            results = _run_dask(tasks, *_dask_client(scheduler))
        elif workers == 1:
            results = _run_serial(tasks)
        else:
            results = _run_pool(tasks, min(workers, max(len(tasks), 1)))
        bar = tqdm(
            total=len(sources),
            initial=n_done_before,
            unit="source",
            desc="TL sources",
            file=sys.stderr,
            disable=not progress,
            dynamic_ncols=True,
        )
        try:
            for result in results:
                write_part(parts, result)
                done.add(result.index)
                n_computed += 1
                compute_s += result.compute_s
                if result.status == SOURCE_FAILED:
                    n_failed += 1
                    failed.append({"index": result.index, "message": result.message})
                elif result.status == SOURCE_RETRIED:
                    n_retried += 1
                bar.update(1)
                bar.set_postfix(failed=n_failed, refresh=False)
        finally:
            close = getattr(results, "close", None)
            if close is not None:
                close()
            bar.close()
        common = dict(
            n_sources=len(sources),
            n_done_before=n_done_before,
            n_computed=n_computed,
            n_failed=n_failed,
            n_retried=n_retried,
            compute_s_run=compute_s,
            mean_source_s=compute_s / n_computed if n_computed else float("nan"),
            failed=failed,
        )
        if len(done) < len(sources):
            return report(**common)
        recorded = [valid_part(part_path(parts, i), i, chash) for i in sorted(done)]
        any_failed = any(p is None or p.status == SOURCE_FAILED for p in recorded)
        run_info = {
            "elapsed_s": time.perf_counter() - t0,
            "backend": backend,
            "n_computed_last_run": n_computed,
            "machine": machine_info(),
        }
        if lender is not None:
            run_info["reused_bands"] = {
                "from_table": str(lender.path),
                "from_content_hash": lender.content_hash,
                "from_code_fingerprint": json.loads(lender.attrs.get("provenance_info_json", "{}")).get(
                    "code_fingerprint"
                ),
                "bands_hz": [float(settings.bands.nominal_hz[b]) for b in reused],
            }
        assemble(
            out_path,
            parts,
            settings,
            sources,
            radials,
            hashed,
            info,
            chash,
            ssp_arrays(env, settings),
            run_info,
        )
        if not keep_parts and not any_failed:
            shutil.rmtree(parts, ignore_errors=True)
    return report(assembled=True, **common)
