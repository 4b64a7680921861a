"""Plans kept on disk, so the console shows a scenario it planned before at once.

A plan is stored (pickle, written atomically) under a key that hashes the
scenario (every field), the TL field (name, bands and, for a table-backed
field, the table file's size and time) and the planning code (size and time
of every source file of the core). Changing any of them plans again. The
files are our own derived data in :func:`mute_console.paths.cache_dir`.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import pickle
from pathlib import Path
from typing import Any

from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.paths import PROJECT_ROOT, cache_dir
from mute_console.planning.plan import Plan
from mute_console.scenario import Scenario

log = logging.getLogger(__name__)

CODE_DIR = PROJECT_ROOT / "mute_console"


def _code_fingerprint() -> list[tuple[str, int, int]]:
    out: list[tuple[str, int, int]] = []
    for path in sorted(CODE_DIR.rglob("*.py")):
        if path.relative_to(CODE_DIR).parts[0] in ("console", "cli", "ros"):
            continue
        st = path.stat()
        out.append((str(path.relative_to(CODE_DIR)), st.st_size, st.st_mtime_ns))
    return out


def _field_fingerprint(field: TransmissionLossField) -> dict[str, Any]:
    doc: dict[str, Any] = {"name": field.name, "bands": [float(f) for f in field.bands.centre_hz]}
    for attr in ("path", "table_path", "source_path"):
        p = getattr(field, attr, None)
        if p is not None and Path(p).is_file():
            st = Path(p).stat()
            doc["table"] = [str(p), st.st_size, st.st_mtime_ns]
    return doc


class PlanCache:
    """Pickled plans in ``folder`` (default ``<cache>/console_plans``), keyed by their inputs."""

    def __init__(self, folder: str | Path | None = None) -> None:
        self.folder = Path(folder) if folder is not None else cache_dir() / "console_plans"
        self._code = _code_fingerprint()

    def key(self, scenario: Scenario, field: TransmissionLossField) -> str:
        """Hex digest of the scenario, the field and the planning code."""
        payload = {
            "scenario": scenario.model_dump(mode="json"),
            "field": _field_fingerprint(field),
            "code": self._code,
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:20]

    def path(self, scenario: Scenario, field: TransmissionLossField) -> Path:
        return self.folder / f"{scenario.name}_{self.key(scenario, field)}.pkl"

    def get(self, scenario: Scenario, field: TransmissionLossField) -> Plan | None:
        """The stored plan for these inputs, or None (also for an unreadable file)."""
        path = self.path(scenario, field)
        if not path.is_file():
            return None
        try:
            with path.open("rb") as fh:
                plan = pickle.load(fh)
        except Exception as exc:  # a stale or cut file is just a miss
            log.warning("ignoring unreadable cached plan %s: %s", path, exc)
            return None
        return plan if isinstance(plan, Plan) else None

    def put(self, scenario: Scenario, field: TransmissionLossField, plan: Plan) -> Path:
        """Store ``plan`` for these inputs (atomic rename); returns the file."""
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.path(scenario, field)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(plan, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
        return path
