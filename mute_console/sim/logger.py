"""The voyage logger: everything the twin computed, one record per simulation step.

Per step: time (s) and step duration (s); ship position (UTM m, lat/lon deg),
course (deg true), speed (kn), band and broadband source level
(dB re 1 uPa m), whether an external fix drove it; per whale: position,
depth (m), received level broadband and per band (dB re 1 uPa) and the SEL
accumulated since departure (dB re 1 uPa^2 h).

Whales can appear during a run (detections); the array views pad steps before
a whale existed with NaN. :func:`mute_console.io.step_log.write_step_log`
exports one row per step and whale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.metrics import mean_sel_db
from mute_console.sim.state import ShipState, WhalesState


@dataclass(frozen=True)
class StepRecord:
    """One simulation step: its time ``t_s`` (s) stands for ``dt_s`` (s) centred on it."""

    index: int
    t_s: float
    dt_s: float
    ship: ShipState
    whales: WhalesState


class VoyageLogger:
    """In-memory log of a run (see the module docstring)."""

    def __init__(self) -> None:
        self.records: list[StepRecord] = []
        self._ids: list[str] = []

    def record(self, step: StepRecord) -> None:
        self.records.append(step)
        for wid in step.whales.ids:
            if wid not in self._ids:
                self._ids.append(wid)

    # ------------------------------------------------------------ ship
    @property
    def n_steps(self) -> int:
        return len(self.records)

    @property
    def times_s(self) -> NDArray[np.float64]:
        return np.array([r.t_s for r in self.records], dtype=float)

    @property
    def dt_s(self) -> NDArray[np.float64]:
        return np.array([r.dt_s for r in self.records], dtype=float)

    def ship_array(self, name: str) -> NDArray[np.float64]:
        """A ship field over the steps: ``x_m``, ``y_m``, ``lat``, ``lon``, ``heading_deg``, ``speed_kn``,
        ``source_level_db``, ``source_band_db`` (n_step, n_band) or ``external`` (as 0/1)."""
        return np.array([np.asarray(getattr(r.ship, name), dtype=float) for r in self.records])

    # ------------------------------------------------------------ whales
    @property
    def whale_ids(self) -> tuple[str, ...]:
        """Every whale seen, in order of first appearance."""
        return tuple(self._ids)

    def whale_array(self, name: str) -> NDArray[np.float64]:
        """A whale field over the steps, (n_whale, n_step, ...) in :attr:`whale_ids` order, NaN if absent.

        ``name``: ``x_m``, ``y_m``, ``lat``, ``lon``, ``depth_m``, ``received_db``, ``received_band_db``
        or ``cumulative_sel_db``.
        """
        rows: list[NDArray[np.float64]] = []
        tail: tuple[int, ...] = ()
        for r in self.records:
            w = r.whales
            if name in ("x_m", "y_m"):
                values = w.xy_m[:, 0 if name == "x_m" else 1]
            else:
                values = np.asarray(getattr(w, name), dtype=float)
            tail = values.shape[1:]
            rows.append(values)
        out = np.full((len(self._ids), self.n_steps, *tail), np.nan)
        index = {wid: i for i, wid in enumerate(self._ids)}
        for k, (r, values) in enumerate(zip(self.records, rows, strict=True)):
            for j, wid in enumerate(r.whales.ids):
                out[index[wid], k] = values[j]
        return out

    def whale_history(
        self, whale_id: str
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Times (s), positions (k, 2) (m) and depths (k,) (m) of the steps where ``whale_id`` existed."""
        t, xy, z = [], [], []
        for r in self.records:
            if whale_id in r.whales.ids:
                j = r.whales.ids.index(whale_id)
                t.append(r.t_s)
                xy.append(r.whales.xy_m[j])
                z.append(r.whales.depth_m[j])
        return np.array(t, dtype=float), np.array(xy, dtype=float).reshape(-1, 2), np.array(z, dtype=float)

    # ------------------------------------------------------------ results
    def final_sel_db(self) -> dict[str, float]:
        """SEL accumulated by each whale over the run (dB re 1 uPa^2 h)."""
        out: dict[str, float] = {}
        for r in self.records:
            for wid, sel in zip(r.whales.ids, r.whales.cumulative_sel_db, strict=True):
                out[wid] = float(sel)
        return {wid: out[wid] for wid in self._ids if wid in out}

    def j_s_db(self) -> float:
        """J_s of the run: the mean over whales of their SEL (dB re 1 uPa^2 h); NaN with no steps."""
        sel = list(self.final_sel_db().values())
        return float(mean_sel_db(sel)) if sel else math.nan
