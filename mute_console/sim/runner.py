"""The simulation scheduler: one fixed step at a time, every agent, every step into the shared state.

A :class:`Simulation` owns the clock and the agents of one twin and writes
their output into a :class:`~mute_console.sim.state.TwinState`. Each
:meth:`Simulation.step`:

1. takes the external inputs queued in the state: ship fixes (ship agent),
   whale detections (whale agent), other vessels' AIS reports (traffic
   agent), then asks the optimisation agent whether a
   replan is due (a request, changed constraints, the interval, the end of an
   external fix feed) and replans;
2. advances by one step of ``dt`` seconds. The step's instant is its midpoint
   ``t`` and it stands for ``[t - dt/2, t + dt/2]``: the ship (plan or
   external feed) and the whales (motion model) are put at ``t``, the exposure
   of that sample is metered with the planner's model and added to each
   whale's SEL (the midpoint rule of the planner's exposure sampling); once
   any other vessel has been seen, their noise at the whales is metered too
   (:mod:`~mute_console.sim.traffic`, the ``traffic`` state topic), and added to
   the whales' levels, SEL and J_s only with ``traffic_in_objective``;
3. paces to real time if asked, then writes ``clock``, ``ship`` and
   ``whales`` into the state, logs the step and calls the step hooks.

The default step is the active plan's leg duration / 10, so the steps are the
plan's exposure samples and the logged SEL of a planned voyage equals the
plan's. ``step()`` returns False once the voyage (the active plan's ETA) is
over. Nothing here imports rclpy or viser.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from mute_console.acoustics.bands import power_sum_db
from mute_console.acoustics.tl_field import TransmissionLossField, field_by_name
from mute_console.data.environment import Environment, load_environment
from mute_console.data.geo import utm_to_latlon
from mute_console.errors import MuteError
from mute_console.planning.ais import AisReader
from mute_console.planning.plan import SUBSTEPS, Plan, plan_scenario
from mute_console.planning.speed.problem import DEFAULT_GRID_STEP_M
from mute_console.scenario import Scenario
from mute_console.sim.clock import SimClock
from mute_console.sim.logger import StepRecord, VoyageLogger
from mute_console.sim.meter import ExposureMeter, StepExposure, energy_to_sel_db
from mute_console.sim.planner_agent import PlannerAgent
from mute_console.sim.ship_agent import FIX_TIMEOUT_S, ShipAgent
from mute_console.sim.state import ReplanStatus, TrafficState, TwinState, WhalesState
from mute_console.sim.traffic import TrafficAgent, TrafficMeter
from mute_console.sim.whale_agent import WhaleAgent

StepHook = Callable[[StepRecord], None]


class Simulation:
    """A headless digital twin of one voyage (see the module docstring).

    ``plan`` defaults to :func:`plan_scenario` with ``optimizer``; ``step_s``
    (s) to the plan's exposure sample interval; ``real_time_factor`` None runs
    as fast as possible. ``replan_interval_s`` (s of simulated time) adds
    periodic replans; ``grid_step_m`` (m) is the replans' exposure-table
    spacing. ``clock`` replaces the :class:`SimClock` (tests inject a fake
    wall clock and sleep). ``read_ais`` reads an AIS baseline's file when the twin plans.
    ``traffic_in_objective`` adds other vessels' noise (AIS
    reports in the state) to the whales' received levels, SEL and J_s; off, it is
    metered and reported apart.
    """

    def __init__(
        self,
        state: TwinState,
        scenario: Scenario,
        *,
        env: Environment | None = None,
        field: TransmissionLossField | None = None,
        plan: Plan | None = None,
        step_s: float | None = None,
        real_time_factor: float | None = None,
        optimizer: Literal["ga", "dp"] | None = None,
        replan_interval_s: float | None = None,
        grid_step_m: float = DEFAULT_GRID_STEP_M,
        fix_timeout_s: float = FIX_TIMEOUT_S,
        clock: SimClock | None = None,
        read_ais: AisReader | None = None,
        traffic_in_objective: bool = False,
    ) -> None:
        if step_s is not None and not (math.isfinite(step_s) and step_s > 0):
            raise MuteError(f"step_s must be a finite number of seconds > 0, got {step_s!r}")
        self.state = state
        self.scenario = scenario
        self.env = env or load_environment()
        self.field = field or field_by_name("auto", scenario.environment.source_depth_m)
        if state.scenario is not scenario:
            state.set_scenario(scenario)
        if plan is None:
            plan = plan_scenario(scenario, self.env, self.field, optimizer, read_ais=read_ais)
        self.clock = clock or SimClock(real_time_factor)
        if clock is not None and real_time_factor is not None:
            self.clock.real_time_factor = real_time_factor
        self.ship = ShipAgent(scenario, plan.optimal, self.field.bands, fix_timeout_s=fix_timeout_s)
        self.whales = WhaleAgent(scenario, self.env)
        self.meter = ExposureMeter(scenario, self.field)
        self.traffic = TrafficAgent(self.field.bands)
        self.traffic_meter = TrafficMeter(self.traffic, self.field, scenario.environment.weighting)
        self.traffic_in_objective = bool(traffic_in_objective)
        self.logger = VoyageLogger()
        self.planner = PlannerAgent(
            state, scenario, self.field, plan, optimizer=optimizer, interval_s=replan_interval_s,
            grid_step_m=grid_step_m,
        )  # fmt: skip
        self.step_s = step_s
        self.finished = False
        self.external_fixes = 0
        self.detections = 0
        self._t_s = float(plan.optimal.times_s[0])
        self._index = 0
        self._hooks: list[StepHook] = []
        self._stop = threading.Event()
        self._wall_s = 0.0
        self._replan_wall_s = 0.0
        state.set_plan(plan)
        state.set_replan(ReplanStatus())
        self._check_whales(plan)

    # ------------------------------------------------------------ reading
    @property
    def plan(self) -> Plan:
        """The active plan."""
        return self.planner.plan

    @property
    def t_s(self) -> float:
        """Start time of the next step (s from departure)."""
        return self._t_s

    @property
    def end_time_s(self) -> float:
        """End of the voyage: the active plan's ETA (s from departure)."""
        return self.ship.end_time_s

    def add_step_hook(self, hook: StepHook) -> Callable[[], None]:
        """Call ``hook(record)`` after every step; returns a function that removes it."""
        self._hooks.append(hook)

        def remove() -> None:
            if hook in self._hooks:
                self._hooks.remove(hook)

        return remove

    def _check_whales(self, plan: Plan) -> None:
        xy, _ = self.whales.positions()
        tracks = plan.whales
        if tracks.n_whales != xy.shape[0] or not np.allclose(tracks.xy_m[:, 0], xy, atol=1e-3):
            self.state.notify(
                "warning",
                "the plan's whales are not the scenario's (other seed or count?): "
                "the logged SEL will differ from the plan's",
            )

    # ------------------------------------------------------------ inputs
    def _take_inputs(self, t: float) -> None:
        for fix in self.state.take_ship_fixes():
            try:
                if not np.isfinite(float(self.env.depth_ll(fix.lat, fix.lon))):
                    raise MuteError(f"ship fix ({fix.lat:.5f}, {fix.lon:.5f}) is outside the bathymetry grid")
                self.ship.apply_fix(fix, t)
                self.external_fixes += 1
            except MuteError as exc:
                self.state.notify("warning", f"external ship fix ignored: {exc}")
        for det in self.state.take_detections():
            try:
                what = self.whales.apply_detection(det, t)
                self.detections += 1
                if what == "added":
                    self.state.notify("info", f"whale {det.whale_id} added from a detection")
            except MuteError as exc:
                self.state.notify("warning", str(exc))
        for report in self.state.take_vessel_reports():
            try:
                new = report.has_position and report.mmsi not in self.traffic.seen
                self.traffic.apply(report, t)
                if new:
                    self.state.notify("info", f"vessel {report.mmsi} seen on AIS")
            except MuteError as exc:
                self.state.notify("warning", f"AIS report ignored: {exc}")

    def _traffic(
        self, tk: float, dt: float, ids: tuple[str, ...], xy: np.ndarray, depth: np.ndarray, own: StepExposure
    ) -> tuple[TrafficState | None, StepExposure]:
        """The traffic term of this step (None before any vessel was seen) and the whales' exposure
        with it added when it counts in the objective."""
        if not self.traffic.seen:
            return None, own
        vessels = self.traffic.vessels(tk)
        tx = self.traffic_meter.measure(dt, vessels, ids, xy, depth)
        counted = self.traffic_in_objective
        state = TrafficState(tk, vessels, ids, tx.received_db, tx.cumulative_sel_db, counted)
        if not self.traffic_in_objective:
            return state, own
        total = np.array([self.meter.energy(w) + self.traffic_meter.energy(w) for w in ids])
        both = StepExposure(
            received_band_db=power_sum_db(np.stack([own.received_band_db, tx.received_band_db]), axis=0),
            received_db=power_sum_db(np.stack([own.received_db, tx.received_db]), axis=0),
            energy=own.energy + tx.energy,
            cumulative_sel_db=energy_to_sel_db(total),
        )
        return state, both

    def _step_length(self, t: float) -> float:
        if self.step_s is not None:
            return float(self.step_s)
        return self.ship.leg_duration_at(t) / SUBSTEPS

    def _snap(self, t: float) -> float:
        """``t`` moved onto the nearest leg boundary of the active voyage if within 1 us."""
        times = self.ship.voyage.times_s
        i = int(np.clip(np.searchsorted(times, t), 1, times.size - 1))
        for b in (times[i - 1], times[i]):
            if abs(t - b) < 1e-6:
                return float(b)
        return t

    def replan_now(self, reasons: list[str]) -> bool:
        """Replan at the current time for ``reasons``; True if a new plan is active."""
        t = self._t_s
        pose = self.ship.pose_at(t)
        plan = self.planner.replan(
            t,
            np.array([pose.x_m, pose.y_m]),
            self.ship.leg_duration_at(t),
            self.whales,
            self.logger.whale_history,
            reasons,
        )
        self.clock.resync()
        if plan is None:
            return False
        self.ship.follow(plan.optimal)
        return True

    # ------------------------------------------------------------ stepping
    def step(self) -> bool:
        """Advance one step; False (and nothing happens) once the voyage is over."""
        if self.finished:
            return False
        wall0 = time.perf_counter()
        t = self._t_s
        self._take_inputs(t)
        reasons = self.planner.due(t)
        if self.ship.feed_ended(t):
            reasons.append("external fix feed ended")
        if reasons and t < self.end_time_s - 1e-6:
            t_replan = time.perf_counter()
            self.replan_now(reasons)
            self._replan_wall_s += time.perf_counter() - t_replan
        end = self.end_time_s
        if t >= end - 1e-6:
            self.finished = True
            j_s = self.logger.j_s_db()
            self.state.notify(
                "info", f"voyage complete at t = {end / 3600:.2f} h: J_s {j_s:.2f} dB re 1 uPa^2 h"
            )
            return False
        dt = min(self._step_length(t), end - t)
        tk = t + 0.5 * dt
        pose = self.ship.pose_at(tk)
        ship = self.ship.state_from_pose(pose)
        self.whales.advance_to(tk)
        xy, depth = self.whales.positions()
        ids = self.whales.ids
        exposure = self.meter.measure(tk, dt, (pose.x_m, pose.y_m), pose.speed_kn, ids, xy, depth)
        traffic, exposure = self._traffic(tk, dt, ids, xy, depth, exposure)
        lat, lon = utm_to_latlon(xy[:, 0], xy[:, 1])
        whales = WhalesState(
            t_s=tk,
            ids=ids,
            xy_m=xy,
            lat=np.asarray(lat, dtype=float),
            lon=np.asarray(lon, dtype=float),
            depth_m=depth,
            received_db=exposure.received_db,
            received_band_db=exposure.received_band_db,
            cumulative_sel_db=exposure.cumulative_sel_db,
            detected=self.whales.detected,
        )
        record = StepRecord(self._index, tk, dt, ship, whales)
        self.logger.record(record)
        self._wall_s += time.perf_counter() - wall0
        self.clock.advance_to(tk)
        self.clock.wait_until(tk)
        wall1 = time.perf_counter()
        self.state.set_clock(tk)
        self.state.set_ship(ship)
        self.state.set_whales(whales)
        if traffic is not None:
            self.state.set_traffic(traffic)
        for hook in list(self._hooks):
            hook(record)
        self._t_s = self._snap(t + dt)
        self._index += 1
        self._wall_s += time.perf_counter() - wall1
        return True

    def run(self, max_steps: int | None = None) -> dict[str, Any]:
        """Step until the voyage is over, :meth:`stop` is called or ``max_steps`` steps; the summary."""
        n = 0
        while not self._stop.is_set() and (max_steps is None or n < max_steps) and self.step():
            n += 1
        return self.summary()

    def stop(self) -> None:
        """Make :meth:`run` return after the current step (thread-safe)."""
        self._stop.set()

    # ------------------------------------------------------------ results
    def summary(self) -> dict[str, Any]:
        """The run so far: steps, simulated time, compute time of the steps and of the replans (wall s),
        per-whale SEL and J_s (dB re 1 uPa^2 h)."""
        log = self.logger
        sel = log.final_sel_db()
        sim_s = float(np.sum(log.dt_s)) if log.n_steps else 0.0
        step_s = self._wall_s - self._replan_wall_s
        return {
            "scenario": self.scenario.name,
            "propagation": self.field.name,
            "finished": self.finished,
            "steps": log.n_steps,
            "simulated_h": sim_s / 3600.0,
            "compute_s": self._wall_s - self._replan_wall_s,
            "replan_s": self._replan_wall_s,
            "steps_per_s": log.n_steps / step_s if step_s > 0 else None,
            "real_time_factor": self.clock.real_time_factor,
            "slept_s": self.clock.slept_s,
            "per_whale_sel_db": sel,
            "j_s_db": log.j_s_db(),
            "replans": self.planner.replans,
            "failed_replans": self.planner.failures,
            "external_fixes": self.external_fixes,
            "detections": self.detections,
            "eta_h": self.end_time_s / 3600.0,
            "traffic": self.traffic_summary(),
        }

    def traffic_summary(self) -> dict[str, Any] | None:
        """Other vessels seen on AIS and their SEL at each whale (dB re 1 uPa^2 h); None if none seen."""
        if not self.traffic.seen:
            return None
        sel = self.traffic_meter.sel_db()
        finite = [v for v in sel.values() if math.isfinite(v)]
        return {
            "vessels_seen": len(self.traffic.seen),
            "reports": self.traffic.reports,
            "in_objective": self.traffic_in_objective,
            "per_whale_sel_db": sel,
            "j_s_db": float(np.mean(finite)) if finite and len(finite) == len(sel) else None,
        }
