"""The whale agents: the scenario's whales advanced step by step by the motion model, plus detections.

Model whales (ids ``W1..Wn``, as in ``mute plan``'s output) start where
:func:`~mute_console.whales.whales_for_scenario` puts them and are advanced by
:class:`MotionStepper`, an incremental form of
:func:`~mute_console.whales.motion.simulate_tracks`: the same motion models,
random streams and coastline avoidance, one step at a time, so a run that
steps at the plan's exposure sample times reproduces the plan's whale tracks
exactly.

Detections (a passive acoustic monitoring system,
:class:`~mute_console.sim.state.WhaleDetection`) update a whale with the same
id (it jumps to the detected position and is flagged ``detected``) or add a
new whale. A new whale is dead-reckoned from its last two detections (it stays
put after its first one) and stops where the move would leave valid water.

:meth:`WhaleAgent.forecast` is what the planner uses for the rest of the
voyage: model whales continued by the motion model from their exact current
state (the knowledge ``mute plan`` has), detected whales dead-reckoned.

Units: positions UTM 10N (m), velocities m/s, depths m, times s from departure.
"""

from __future__ import annotations

import copy
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.data.environment import Environment
from mute_console.data.geo import latlon_to_utm
from mute_console.errors import MuteError
from mute_console.scenario import Scenario
from mute_console.sim.state import WhaleDetection
from mute_console.whales.depth import depth_over_seabed
from mute_console.whales.habitat import Habitat
from mute_console.whales.ids import whale_ids
from mute_console.whales.motion import (
    LinearMotion,
    MotionModel,
    OUMotion,
    StaticMotion,
    WhaleStates,
    _avoid,
    _ou_step,
    _random_velocity,
    _rng,
    motion_model,
)
from mute_console.whales.placement import fixed_whales, habitat_for, sample_whales

MAX_DETECTED_SPEED_M_S = 4.0
"""Velocities estimated from detections are capped at this speed (m/s), the SRKW sustained maximum."""


class MotionStepper:
    """Whales under ``model`` advanced one step at a time (see the module docstring).

    The first :meth:`advance_to` fixes the start time (positions stay the
    initial ones); every later call moves the whales to that time.
    """

    def __init__(
        self, initial: WhaleStates, model: MotionModel, habitat: Habitat | None, seed: int = 0
    ) -> None:
        self.model = model
        self.habitat = habitat
        self.xy_m = initial.xy_m.astype(float).copy()
        self.preferred_depth_m = np.asarray(initial.depth_m, dtype=float).ravel().copy()
        n = self.xy_m.shape[0]
        if n < 1:
            raise MuteError("need at least one whale")
        self._rng = _rng(seed, 2)
        if isinstance(model, LinearMotion):
            self.velocity_m_s = _random_velocity(n, model.speed, self._rng)
            self._mu = np.zeros_like(self.velocity_m_s)
        elif isinstance(model, OUMotion):
            self._mu = model.drift_fraction * _random_velocity(n, model.speed, self._rng)
            self.velocity_m_s = self._mu + model.sigma_m_s * self._rng.standard_normal((n, 2))
        else:
            self.velocity_m_s = np.zeros((n, 2))
            self._mu = np.zeros_like(self.velocity_m_s)
        self.avoidance_events = np.zeros(n, dtype=np.int64)
        self.t_s: float | None = None

    @property
    def n(self) -> int:
        return int(self.xy_m.shape[0])

    def advance_to(self, t_s: float) -> None:
        """Move the whales to time ``t_s`` (s); the first call only sets the start time."""
        t = float(t_s)
        if self.t_s is None:
            self.t_s = t
            return
        dt = t - self.t_s
        if dt < -1e-9:
            raise MuteError(f"whales cannot move backwards in time ({t:.3f} s < {self.t_s:.3f} s)")
        if dt <= 0.0:
            return
        if not isinstance(self.model, StaticMotion):
            if isinstance(self.model, LinearMotion):
                disp = self.velocity_m_s * dt
            else:
                self.velocity_m_s, disp = _ou_step(self.velocity_m_s, self._mu, dt, self.model, self._rng)
            if self.habitat is not None:
                changed = _avoid(self.habitat, self.xy_m, disp, self.velocity_m_s, self._mu, self._rng)
                self.avoidance_events[changed] += 1
            self.xy_m = self.xy_m + disp
        self.t_s = t

    def depth_m(self) -> NDArray[np.float64]:
        """Current depths (m): the preferred depth clipped to the local seabed, as in ``simulate_tracks``."""
        pref = self.preferred_depth_m
        if self.habitat is None:
            return pref.copy()
        return depth_over_seabed(pref, self.habitat.seabed_m(self.xy_m[:, 0], self.xy_m[:, 1]))

    def move_whale(self, i: int, xy_m: ArrayLike, depth_m: float) -> None:
        """Put whale ``i`` at ``xy_m`` (m) with preferred depth ``depth_m`` (m) (a detection)."""
        self.xy_m[i] = np.asarray(xy_m, dtype=float)
        self.preferred_depth_m[i] = float(depth_m)

    def copy(self) -> MotionStepper:
        """An independent copy (state and random stream) for forecasting."""
        return copy.deepcopy(self)


def initial_whales(scenario: Scenario, env: Environment) -> WhaleStates:
    """The scenario's whales at the start, exactly as :func:`~mute_console.whales.whales_for_scenario`."""
    cfg = scenario.whales
    habitat = habitat_for(env)
    if cfg.source == "fixed":
        return fixed_whales(cfg.fixed, habitat)
    return sample_whales(env, cfg.count, cfg.seed, habitat=habitat)


class WhaleAgent:
    """All whales of a run: model whales from the scenario and whales added by detections."""

    def __init__(self, scenario: Scenario, env: Environment) -> None:
        self.habitat = habitat_for(env)
        cfg = scenario.whales
        self.model = motion_model(cfg.motion)
        self.stepper = MotionStepper(initial_whales(scenario, env), self.model, self.habitat, seed=cfg.seed)
        n = self.stepper.n
        self.model_ids: list[str] = list(whale_ids(n))
        self._model_detected = [False] * n
        # whales added by detections
        self._extra_ids: list[str] = []
        self._extra_xy = np.zeros((0, 2))
        self._extra_vel = np.zeros((0, 2))
        self._extra_depth = np.zeros(0)
        self._extra_last: list[tuple[float, NDArray[np.float64]]] = []
        self.t_s: float | None = None

    # ------------------------------------------------------------ stepping
    def advance_to(self, t_s: float) -> None:
        """Move every whale to ``t_s`` (s); the first call sets the start time."""
        t = float(t_s)
        prev = self.t_s
        self.stepper.advance_to(t)
        if prev is not None and t > prev and self._extra_ids:
            dt = t - prev
            target = self._extra_xy + self._extra_vel * dt
            ok = self.habitat.valid_moves(
                self._extra_xy[:, 0], self._extra_xy[:, 1], target[:, 0], target[:, 1]
            )
            self._extra_xy = np.where(ok[:, None], target, self._extra_xy)
            self._extra_vel = np.where(ok[:, None], self._extra_vel, 0.0)
        self.t_s = t if prev is None else max(prev, t)

    def apply_detection(self, det: WhaleDetection, now_s: float) -> str:
        """Add or update whale ``det.whale_id``; returns ``"added"`` or ``"updated"``.

        Raises MuteError (nothing changes) for a position that is not valid water.
        """
        if not (math.isfinite(det.lat) and math.isfinite(det.lon) and math.isfinite(det.depth_m)):
            raise MuteError(f"whale detection {det.whale_id!r}: position and depth must be finite")
        if det.depth_m < 0:
            raise MuteError(f"whale detection {det.whale_id!r}: depth_m must be >= 0 m, got {det.depth_m:g}")
        x, y = (float(c) for c in latlon_to_utm(det.lat, det.lon))
        if not bool(self.habitat.valid_points(np.array([x]), np.array([y]))[0]):
            raise MuteError(
                f"whale detection {det.whale_id!r} at ({det.lat:.5f}, {det.lon:.5f}) is not in water "
                f"at least {self.habitat.min_seabed_m:g} m deep; ignored"
            )
        xy = np.array([x, y])
        t = now_s if det.t_s is None else min(float(det.t_s), now_s)
        if det.whale_id in self.model_ids:
            i = self.model_ids.index(det.whale_id)
            self.stepper.move_whale(i, xy, det.depth_m)
            self._model_detected[i] = True
            return "updated"
        if det.whale_id in self._extra_ids:
            j = self._extra_ids.index(det.whale_id)
            t_prev, xy_prev = self._extra_last[j]
            vel = np.zeros(2)
            if t - t_prev > 1e-6:
                vel = (xy - xy_prev) / (t - t_prev)
                speed = float(np.hypot(*vel))
                if speed > MAX_DETECTED_SPEED_M_S:
                    vel *= MAX_DETECTED_SPEED_M_S / speed
            self._extra_xy[j], self._extra_vel[j], self._extra_depth[j] = xy, vel, det.depth_m
            self._extra_last[j] = (t, xy)
            return "updated"
        self._extra_ids.append(det.whale_id)
        self._extra_xy = np.vstack([self._extra_xy, xy[None, :]])
        self._extra_vel = np.vstack([self._extra_vel, np.zeros((1, 2))])
        self._extra_depth = np.append(self._extra_depth, det.depth_m)
        self._extra_last.append((t, xy))
        return "added"

    # ------------------------------------------------------------ reading
    @property
    def ids(self) -> tuple[str, ...]:
        return (*self.model_ids, *self._extra_ids)

    @property
    def n(self) -> int:
        return len(self.model_ids) + len(self._extra_ids)

    @property
    def detected(self) -> tuple[bool, ...]:
        return (*self._model_detected, *([True] * len(self._extra_ids)))

    def positions(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Current positions (n, 2) (m) and depths (n,) (m), in :attr:`ids` order."""
        extra_depth = self._extra_depth
        if self._extra_ids:
            seabed = self.habitat.seabed_m(self._extra_xy[:, 0], self._extra_xy[:, 1])
            extra_depth = depth_over_seabed(extra_depth, seabed)
        return (
            np.vstack([self.stepper.xy_m, self._extra_xy]),
            np.concatenate([self.stepper.depth_m(), extra_depth]),
        )

    def velocities(self) -> NDArray[np.float64]:
        """Current velocities (n, 2) (m/s)."""
        return np.vstack([self.stepper.velocity_m_s, self._extra_vel])

    def forecast(self, times_s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forecast positions (n, m, 2) (m) and depths (n, m) (m) at ``times_s`` (s, increasing).

        Times before the agent's current time get the current state.
        """
        t = np.asarray(times_s, dtype=float).ravel()
        if np.any(np.diff(t) < 0):
            raise MuteError("forecast times must be increasing (s)")
        now = self.t_s if self.t_s is not None else (float(t[0]) if t.size else 0.0)
        sim = self.stepper.copy()
        if sim.t_s is None:
            sim.t_s = now
        n_model, m = sim.n, t.size
        xy = np.empty((self.n, m, 2))
        depth = np.empty((self.n, m))
        for k, tk in enumerate(t):
            sim.advance_to(max(float(tk), now))
            xy[:n_model, k] = sim.xy_m
            depth[:n_model, k] = sim.depth_m()
        if self._extra_ids:
            lead = np.maximum(t - now, 0.0)
            xy[n_model:] = self._extra_xy[:, None, :] + self._extra_vel[:, None, :] * lead[None, :, None]
            _, z = self.positions()
            depth[n_model:] = z[n_model:, None]
        return xy, depth
