"""The plans an operator has seen, compared side by side against one fixed reference baseline.

Each replan builds its own synthetic baseline at the requested ETA, so the
plan's own "delta vs baseline" moves when the ETA does. The history keeps
the baseline of the first plan of a scenario as **the reference** and
compares every plan with it: J_s and per-whale SEL (dB re 1 uPa^2 h), ETA
(h), distance (NM), hours at the minimum speed (h), the number of speed
changes and the fuel estimate (t, :mod:`mute_console.planning.fuel`). It
keeps the current and the previous plan, and any plan the operator pins.
Opening another scenario starts a new history.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from mute_console.console.levels import level_text
from mute_console.errors import MuteError
from mute_console.planning.fuel import FuelModel
from mute_console.planning.plan import Plan
from mute_console.voyage import Voyage
from mute_console.whales.ids import whale_id

SPEED_STEP_KN = 0.05
"""Speed differences below this (kn) between legs are not counted as a speed change."""


@dataclass(frozen=True)
class VoyageFigures:
    """What the history compares for one voyage (J_s and SEL dB re 1 uPa^2 h, ETA h, NM, h)."""

    j_s_db: float
    sel_db: tuple[float, ...]
    eta_h: float
    distance_nm: float
    hours_at_min_speed_h: float
    speed_changes: int
    fuel_t: float
    """Fuel estimate (t), comparable between voyages of one ship only."""

    @classmethod
    def of(
        cls, voyage: Voyage, sel_db: Any, j_s_db: float, speed_min_kn: float, fuel: FuelModel
    ) -> VoyageFigures:
        v = np.asarray(voyage.speeds_kn, dtype=float)
        slow = v <= speed_min_kn + SPEED_STEP_KN
        return cls(
            j_s_db=float(j_s_db),
            sel_db=tuple(float(s) for s in np.asarray(sel_db, dtype=float)),
            eta_h=float(voyage.eta_h),
            distance_nm=float(voyage.tdt_nm),
            hours_at_min_speed_h=float(np.sum(voyage.leg_duration_s[slow]) / 3600.0),
            speed_changes=int(np.count_nonzero(np.abs(np.diff(v)) >= SPEED_STEP_KN)),
            fuel_t=fuel.fuel_t(voyage),
        )


@dataclass(frozen=True)
class PlanRecord:
    """One plan of the history."""

    number: int
    plan: Plan
    label: str
    """Who or what made it (``startup``, ``Replan by tab 2``)."""
    time: datetime
    figures: VoyageFigures


class PlanHistory:
    """Plans of the current scenario and the reference baseline (see the module doc); thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.reset()

    def reset(self) -> None:
        """Forget every plan (a new scenario)."""
        with self._lock:
            self.reference: VoyageFigures | None = None
            self.reference_label = ""
            self._records: list[PlanRecord] = []
            self._pinned: set[int] = set()
            self._count = 0

    def add(self, plan: Plan, label: str = "") -> PlanRecord:
        """Record a new current plan; the first one's baseline becomes the reference."""
        with self._lock:
            for r in self._records:  # a plan shown again becomes the current one
                if r.plan is plan:
                    self._records = [*(x for x in self._records if x is not r), r]
                    return r
            vmin = float(plan.scenario.ship.speed_min_kn)
            fuel = FuelModel.for_scenario(plan.scenario)
            if self.reference is None:
                self.reference = VoyageFigures.of(
                    plan.baseline, plan.baseline_exposure.sel_db, plan.baseline_exposure.j_s_db, vmin, fuel
                )
                self.reference_label = f"baseline, ETA {plan.baseline.eta_h:g} h"
            self._count += 1
            figures = VoyageFigures.of(
                plan.optimal, plan.optimal_exposure.sel_db, plan.optimal_exposure.j_s_db, vmin, fuel
            )
            record = PlanRecord(self._count, plan, label, datetime.now(UTC), figures)
            self._records.append(record)
            keep = {r.number for r in self._records[-2:]} | self._pinned
            self._records = [r for r in self._records if r.number in keep]
            return record

    def pin(self, number: int | None = None) -> PlanRecord:
        """Keep plan ``number`` (default: the current one) in the history; MuteError if unknown."""
        with self._lock:
            if not self._records:
                raise MuteError("no plan to pin yet")
            n = self._records[-1].number if number is None else int(number)
            if n not in {r.number for r in self._records}:
                raise MuteError(f"plan {n} is no longer in the history")
            self._pinned.add(n)
            return next(r for r in self._records if r.number == n)

    def unpin_all(self) -> None:
        with self._lock:
            self._pinned.clear()
            keep = {r.number for r in self._records[-2:]}
            self._records = [r for r in self._records if r.number in keep]

    @property
    def records(self) -> list[PlanRecord]:
        """Pinned plans, then the previous, then the current (oldest first)."""
        with self._lock:
            return list(self._records)

    @property
    def current(self) -> PlanRecord | None:
        with self._lock:
            return self._records[-1] if self._records else None

    def role(self, record: PlanRecord) -> str:
        """``current``, ``previous`` or ``pinned`` (a pinned current plan is ``current``)."""
        records = self.records
        if records and record.number == records[-1].number:
            return "current"
        if len(records) > 1 and record.number == records[-2].number:
            return "previous" + (", pinned" if record.number in self._pinned else "")
        return "pinned"

    def markdown(self) -> str:
        """The comparison table: one column per plan, the reference baseline first."""
        ref, records = self.reference, self.records
        if ref is None or not records:
            return "*no plan yet*"
        heads = [f"reference {self.reference_label}"] + [f"plan {r.number} ({self.role(r)})" for r in records]
        cols = [ref] + [r.figures for r in records]

        def delta(f: VoyageFigures) -> str:
            d = f.j_s_db - ref.j_s_db
            return f"{d:+.2f}" if np.isfinite(d) else "-"

        rows: list[tuple[str, list[str]]] = [
            ("J_s (dB re 1 uPa² h)", [level_text(f.j_s_db, 2) for f in cols]),
            ("Δ J_s vs reference (dB)", ["0.00"] + [delta(f) for f in cols[1:]]),
            ("ETA (h)", [f"{f.eta_h:.2f}" for f in cols]),
            ("distance (NM)", [f"{f.distance_nm:.1f}" for f in cols]),
            ("hours at min speed (h)", [f"{f.hours_at_min_speed_h:.2f}" for f in cols]),
            ("speed changes", [str(f.speed_changes) for f in cols]),
            ("fuel, estimate (t)", [f"{f.fuel_t:.1f}" for f in cols]),
        ]
        n_whales = max(len(f.sel_db) for f in cols)
        for w in range(n_whales):
            rows.append(
                (
                    f"{whale_id(w)} SEL (dB re 1 uPa² h)",
                    [level_text(f.sel_db[w], 2) if w < len(f.sel_db) else "-" for f in cols],
                )
            )
        lines = ["| | " + " | ".join(heads) + " |", "|---|" + "---:|" * len(heads)]
        lines += [f"| {name} | " + " | ".join(values) + " |" for name, values in rows]
        return "\n".join(lines)
