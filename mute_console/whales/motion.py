"""Whale motion over a voyage: static, the paper's random linear velocity, or an OU velocity process.

Models (positions in UTM 10N m, velocities in m/s, times in s):

* :class:`StaticMotion`: whales stay where they are.
* :class:`LinearMotion` (the MUTE-DSS paper's model): each whale gets one
  velocity vector, heading uniform on [0, 360) deg and speed from
  :data:`SRKW_SPEED`, and keeps it.
* :class:`OUMotion`: the velocity is an Ornstein-Uhlenbeck process,
  ``dv = -(v - mu) / tau dt + sqrt(2 s^2 / tau) dW`` per component (the
  continuous-time correlated random walk of Johnson, London, Lea & Durban
  2008, Ecology 89:1208; the "correlated velocity model" of Gurarie et al.
  2017, Movement Ecology 5:13). The velocity autocorrelation is
  ``exp(-lag / tau)``; with ``mu = 0`` the speed is Rayleigh distributed with
  mean ``mean_speed_m_s`` (so ``s = mean_speed / sqrt(pi / 2)``). ``mu`` is
  ``drift_fraction`` times a paper-style linear velocity (0: an unbiased
  wanderer, 1: fluctuations about the linear model). Positions and velocities
  are advanced with the exact Gaussian transition of the process, so any step
  length is exact.

Coastline avoidance (linear and OU): a step whose straight move is not valid
(:meth:`Habitat.valid_moves`: land polygon, land or too-shallow grid cell,
grid edge) is replaced, in order, by the move and velocity mirrored about the
local coast normal (if the whale was heading towards the coast), then rotated
by +-45, +-90, +-135 and 180 deg (sign order random per whale), and if none
is valid the whale stays put for that step and reverses. The first valid
candidate is kept, so every recorded step is a valid move and tracks never
cross land. For OU the mean velocity ``mu`` is transformed with the velocity.

Depth: each whale keeps its preferred depth (from placement) except where the
local seabed is shallower: depth(t) = min(preferred, seabed(t) - 1 m), at
least 1 m (:func:`~mute_console.whales.depth.depth_over_seabed`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.data.geo import utm_to_latlon
from mute_console.errors import MuteError
from mute_console.whales.depth import depth_over_seabed

if TYPE_CHECKING:
    from mute_console.whales.habitat import Habitat

MOTION_NAMES: tuple[str, ...] = ("static", "linear", "ou")


@dataclass(frozen=True)
class SpeedDistribution:
    """Lognormal swimming speed (m/s) truncated to [min_m_s, max_m_s].

    Default: median 1.6 m/s, log-sd 0.35 (90 % within 0.9-2.8 m/s, mean 1.7 m/s),
    truncated to 0.3-4.0 m/s; chosen to match the mean travelling speeds of
    about 1.5-2 m/s reported for Southern Residents from shore-based theodolite
    tracking in Haro Strait (Williams & Noren 2009, Mar. Mamm. Sci. 25:327) and
    the 1.7-2.4 m/s minimum-cost-of-transport speeds of tagged killer whales
    (Roos, Wu & Miller 2016, J. Exp. Biol. 219:2066). Bursts above 4 m/s are
    short and not modelled.
    """

    median_m_s: float = 1.6
    sigma_log: float = 0.35
    min_m_s: float = 0.3
    max_m_s: float = 4.0

    def __post_init__(self) -> None:
        if not (0.0 < self.min_m_s < self.median_m_s < self.max_m_s) or self.sigma_log <= 0.0:
            raise MuteError("speed distribution: need 0 < min < median < max and sigma_log > 0")

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` speeds (m/s), inverse-CDF sampling of the truncated lognormal."""
        from scipy.special import ndtr, ndtri  # on first use: a slow import the CLI does not need

        mu = np.log(self.median_m_s)
        lo = ndtr((np.log(self.min_m_s) - mu) / self.sigma_log)
        hi = ndtr((np.log(self.max_m_s) - mu) / self.sigma_log)
        u = lo + (hi - lo) * rng.random(n)
        return np.exp(mu + self.sigma_log * ndtri(u))

    @property
    def mean_m_s(self) -> float:
        """Mean of the untruncated lognormal (m/s)."""
        return float(self.median_m_s * np.exp(0.5 * self.sigma_log**2))


SRKW_SPEED = SpeedDistribution()
"""The default SRKW swimming-speed distribution."""


@dataclass(frozen=True)
class StaticMotion:
    """Whales do not move."""

    name: str = field(default="static", init=False)


@dataclass(frozen=True)
class LinearMotion:
    """The paper's model: one random constant velocity per whale (uniform heading, speed from ``speed``)."""

    speed: SpeedDistribution = SRKW_SPEED
    name: str = field(default="linear", init=False)


@dataclass(frozen=True)
class OUMotion:
    """Ornstein-Uhlenbeck velocity: time scale ``tau_s`` (s), mean speed ``mean_speed_m_s`` (m/s).

    Default tau = 900 s (15 min: headings decorrelate over tens of minutes,
    an assumption; no OU fit to SRKW tracks is public) and mean speed 1.6 m/s
    (the median of :data:`SRKW_SPEED`).
    """

    tau_s: float = 900.0
    mean_speed_m_s: float = 1.6
    drift_fraction: float = 0.0
    speed: SpeedDistribution = SRKW_SPEED
    """Speed distribution of the drift velocity ``mu`` (used when ``drift_fraction`` > 0)."""
    name: str = field(default="ou", init=False)

    def __post_init__(self) -> None:
        if self.tau_s <= 0.0 or self.mean_speed_m_s < 0.0 or self.drift_fraction < 0.0:
            raise MuteError("OU motion: need tau_s > 0, mean_speed_m_s >= 0 and drift_fraction >= 0")

    @property
    def sigma_m_s(self) -> float:
        """Stationary standard deviation (m/s) of each velocity component about ``mu``."""
        return float(self.mean_speed_m_s / np.sqrt(np.pi / 2.0))


MotionModel = StaticMotion | LinearMotion | OUMotion


def motion_model(name: str) -> MotionModel:
    """The default model called ``name`` (``static``, ``linear`` or ``ou``)."""
    models: dict[str, MotionModel] = {"static": StaticMotion(), "linear": LinearMotion(), "ou": OUMotion()}
    if name not in models:
        raise MuteError(f"unknown whale motion {name!r}; choose one of {', '.join(MOTION_NAMES)}")
    return models[name]


def motion_summary(model: MotionModel) -> dict[str, Any]:
    """Name and parameters of a motion model (for JSON output)."""
    out: dict[str, Any] = asdict(model)
    if isinstance(model, OUMotion):
        out["sigma_m_s"] = model.sigma_m_s
    return out


@dataclass(frozen=True)
class WhaleStates:
    """Whales at the start: position (UTM m) and preferred depth (m)."""

    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    depth_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        n = np.asarray(self.x_m).size
        if np.asarray(self.y_m).size != n or np.asarray(self.depth_m).size != n:
            raise MuteError("whale states: x, y and depth must have the same length")

    @property
    def n(self) -> int:
        """Number of whales."""
        return int(np.asarray(self.x_m).size)

    @property
    def xy_m(self) -> NDArray[np.float64]:
        """Positions (UTM m), (n, 2)."""
        return np.column_stack([np.asarray(self.x_m, float), np.asarray(self.y_m, float)])


@dataclass
class WhaleTracks:
    """Whale positions and depths over time (all whales share ``times_s``)."""

    times_s: NDArray[np.float64]
    """Times (s), (n_time,)."""
    xy_m: NDArray[np.float64]
    """Positions (UTM 10N m), (n_whale, n_time, 2)."""
    depth_m: NDArray[np.float64]
    """Depth below the surface (m), (n_whale, n_time)."""
    velocity_m_s: NDArray[np.float64]
    """Velocity (m/s) at each time, (n_whale, n_time, 2); for OU the process state (not a step mean)."""
    motion: str
    avoidance_events: NDArray[np.int64]
    """Steps per whale on which coastline avoidance changed the move, (n_whale,)."""
    info: dict[str, Any] = field(default_factory=dict)
    avoided: NDArray[np.bool_] | None = None
    """Whether avoidance changed whale ``w``'s move onto time ``k``, (n_whale, n_time); None when not
    recorded (resampled tracks). :meth:`head` needs it to count a shorter span's events."""

    @property
    def n_whales(self) -> int:
        return int(self.xy_m.shape[0])

    @property
    def n_times(self) -> int:
        return int(self.times_s.size)

    def latlon(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Latitude and longitude (deg), each (n_whale, n_time)."""
        lat, lon = utm_to_latlon(self.xy_m[..., 0], self.xy_m[..., 1])
        return lat, lon

    def head(self, n_times: int) -> WhaleTracks:
        """The first ``n_times`` samples: exactly the tracks a simulation over those times gives (the
        motion is causal), with the avoidance events counted over them."""
        if not 1 <= n_times <= self.n_times:
            raise MuteError(f"head of {n_times} samples out of {self.n_times}")
        if n_times == self.n_times:
            return self
        if self.avoided is None:
            raise MuteError("these tracks do not record avoidance per step: cannot take a head")
        avoided = self.avoided[:, :n_times]
        return WhaleTracks(
            times_s=self.times_s[:n_times].copy(),
            xy_m=self.xy_m[:, :n_times].copy(),
            depth_m=self.depth_m[:, :n_times].copy(),
            velocity_m_s=self.velocity_m_s[:, :n_times].copy(),
            motion=self.motion,
            avoidance_events=avoided.sum(axis=1).astype(np.int64),
            info=dict(self.info),
            avoided=avoided.copy(),
        )

    def at_times(self, times_s: ArrayLike) -> WhaleTracks:
        """The same tracks at ``times_s`` (s, increasing): linear in time, held beyond the ends.

        Positions, depths and velocities are interpolated; a time that is one of
        ``self.times_s`` gives that sample exactly.
        """
        t = np.asarray(times_s, dtype=float).ravel()
        if t.size < 1 or np.any(np.diff(t) <= 0):
            raise MuteError("whale track times must be a strictly increasing 1-D array (s)")
        tt = np.asarray(self.times_s, dtype=float)
        if tt.size == 1:
            idx, w = np.zeros(t.size, dtype=np.intp), np.zeros(t.size)
            nxt = idx
        else:
            tc = np.clip(t, tt[0], tt[-1])
            idx = np.clip(np.searchsorted(tt, tc, side="right") - 1, 0, tt.size - 2)
            w = (tc - tt[idx]) / (tt[idx + 1] - tt[idx])
            nxt = idx + 1

        def lerp(a: NDArray[np.float64]) -> NDArray[np.float64]:
            a = np.asarray(a, dtype=float)
            shape = (1, t.size) + (1,) * (a.ndim - 2)
            ww = w.reshape(shape)
            return np.where(ww == 0.0, a[:, idx], a[:, idx] * (1.0 - ww) + a[:, nxt] * ww)

        info = dict(self.info)
        info["resampled_from"] = f"{tt.size} times, {tt[0]:.1f}-{tt[-1]:.1f} s"
        return WhaleTracks(
            times_s=t.copy(),
            xy_m=lerp(self.xy_m),
            depth_m=lerp(self.depth_m),
            velocity_m_s=lerp(self.velocity_m_s),
            motion=self.motion,
            avoidance_events=np.asarray(self.avoidance_events).copy(),
            info=info,
        )

    def distance_m(self) -> NDArray[np.float64]:
        """Path length travelled by each whale (m), (n_whale,)."""
        return np.hypot(*np.moveaxis(np.diff(self.xy_m, axis=1), -1, 0)).sum(axis=1)

    def to_json(self, every: int = 1) -> list[dict[str, Any]]:
        """Per whale: id, path length, avoidance count and the track as ``{t_s, lat, lon, depth_m}``."""
        lat, lon = self.latlon()
        idx = np.unique(np.r_[np.arange(0, self.n_times, max(int(every), 1)), self.n_times - 1])
        dist = self.distance_m()
        out = []
        for w in range(self.n_whales):
            out.append(
                {
                    "id": w + 1,
                    "distance_km": round(float(dist[w]) / 1000.0, 3),
                    "avoidance_events": int(self.avoidance_events[w]),
                    "track": [
                        {
                            "t_s": round(float(self.times_s[k]), 3),
                            "lat": round(float(lat[w, k]), 6),
                            "lon": round(float(lon[w, k]), 6),
                            "depth_m": round(float(self.depth_m[w, k]), 2),
                        }
                        for k in idx
                    ],
                }
            )
        return out


def _rng(seed: int, stream: int) -> np.random.Generator:
    """Independent generator for ``stream`` of ``seed`` (any int, negative allowed)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFF_FFFF_FFFF_FFFF, stream]))


class _Streams:
    """One random generator per group of consecutive whales (ensemble draws simulated together).

    Every draw takes the numbers a run of its group alone would take, in the same order,
    so simulating groups together gives each group's tracks bit for bit.
    """

    def __init__(self, rngs: list[np.random.Generator], sizes: list[int]) -> None:
        self.rngs = rngs
        self.bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)

    def groups(self, index: NDArray[np.intp]) -> NDArray[np.intp] | None:
        """The group of each whale ``index``; None for one group."""
        if len(self.rngs) == 1:
            return None
        return np.searchsorted(self.bounds, index, side="right") - 1

    def random(self, index: NDArray[np.intp]) -> NDArray[np.float64]:
        """One uniform [0, 1) number per whale ``index`` (sorted), each from its group's generator."""
        if len(self.rngs) == 1:
            return self.rngs[0].random(index.size)
        group = np.searchsorted(self.bounds, index, side="right") - 1
        out = np.empty(index.size)
        for g in np.unique(group):
            sel = group == g
            out[sel] = self.rngs[g].random(int(sel.sum()))
        return out

    def standard_normal(self) -> NDArray[np.float64]:
        """Standard normals shaped (2, n_whale, 2), each group's from its generator."""
        return np.concatenate(
            [r.standard_normal((2, int(b - a), 2)) for r, a, b in zip(self.rngs, self.bounds[:-1],
                                                                       self.bounds[1:], strict=True)],
            axis=1,
        )  # fmt: skip

    def velocity(self, speed: SpeedDistribution) -> NDArray[np.float64]:
        """A paper-style random velocity per whale (m/s), (n_whale, 2), each group's from its generator."""
        sizes = np.diff(self.bounds)
        return np.concatenate(
            [_random_velocity(int(n), speed, r) for r, n in zip(self.rngs, sizes, strict=True)], axis=0
        )

    def normal_pairs(self, n: int) -> NDArray[np.float64]:
        """Standard normals shaped (n_whale, 2), each group's from its generator."""
        sizes = np.diff(self.bounds)
        return np.concatenate([r.standard_normal((int(k), 2)) for r, k in zip(self.rngs, sizes, strict=True)])


def _random_velocity(n: int, speed: SpeedDistribution, rng: np.random.Generator) -> NDArray[np.float64]:
    heading = rng.uniform(0.0, 2.0 * np.pi, n)  # clockwise from north
    s = speed.sample(n, rng)
    return np.column_stack([s * np.sin(heading), s * np.cos(heading)])


def _streams(rng: _Streams | np.random.Generator, n: int) -> _Streams:
    """``rng`` as :class:`_Streams` (a plain generator serves all ``n`` whales, as before groups)."""
    return rng if isinstance(rng, _Streams) else _Streams([rng], [n])


def _ou_step(
    v: NDArray[np.float64],
    mu: NDArray[np.float64],
    dt: float,
    model: OUMotion,
    rng: _Streams | np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact OU transition over ``dt`` (s): new velocity (m/s) and displacement (m), each (n, 2)."""
    tau, s2 = model.tau_s, model.sigma_m_s**2
    h = dt / tau
    a = np.exp(-h)
    one_minus_a = -np.expm1(-h)
    var_v = s2 * -np.expm1(-2.0 * h)
    var_x = s2 * tau**2 * (2.0 * h + 4.0 * np.expm1(-h) - np.expm1(-2.0 * h))
    cov = s2 * tau * one_minus_a**2
    z = _streams(rng, v.shape[0]).standard_normal()
    dev = v - mu
    if var_v > 0.0:
        xi_v = np.sqrt(var_v) * z[0]
        xi_x = cov / np.sqrt(var_v) * z[0] + np.sqrt(max(var_x - cov**2 / var_v, 0.0)) * z[1]
    else:
        xi_v = np.zeros_like(v)
        xi_x = np.zeros_like(v)
    v_new = mu + a * dev + xi_v
    disp = mu * dt + tau * one_minus_a * dev + xi_x
    return v_new, disp


_ROTATIONS_DEG: tuple[float, ...] = (45.0, 90.0, 135.0)


def _rotate(vec: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack([c * vec[:, 0] - s * vec[:, 1], s * vec[:, 0] + c * vec[:, 1]])


def _avoid(
    habitat: Habitat,
    p: NDArray[np.float64],
    disp: NDArray[np.float64],
    vel: NDArray[np.float64],
    mu: NDArray[np.float64],
    rng: _Streams | np.random.Generator,
) -> NDArray[np.int64]:
    """Replace invalid moves in place (see the module docstring); return the indices that were changed."""
    rng = _streams(rng, p.shape[0])
    target = p + disp
    ok = habitat.valid_moves(p[:, 0], p[:, 1], target[:, 0], target[:, 1], rng.groups(np.arange(p.shape[0])))
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return bad
    d0, v0, m0 = disp[bad].copy(), vel[bad].copy(), mu[bad].copy()
    pending = np.ones(bad.size, dtype=bool)

    def attempt(
        d_new: NDArray[np.float64],
        v_new: NDArray[np.float64],
        m_new: NDArray[np.float64],
        allowed: NDArray[np.bool_],
    ) -> None:
        try_ = pending & allowed
        if not try_.any():
            return
        i = np.flatnonzero(try_)
        w = bad[i]
        tgt = p[w] + d_new[i]
        good = habitat.valid_moves(p[w, 0], p[w, 1], tgt[:, 0], tgt[:, 1], rng.groups(w))
        j, wj = i[good], w[good]
        disp[wj], vel[wj], mu[wj] = d_new[j], v_new[j], m_new[j]
        pending[j] = False

    # 1. mirror about the outward coast normal, if heading towards the coast
    nrm = habitat.outward_normal(p[bad, 0], p[bad, 1])
    towards = (np.einsum("ij,ij->i", d0, nrm) < 0.0) & (np.abs(nrm).sum(axis=1) > 0.0)

    def mirror(vec: NDArray[np.float64]) -> NDArray[np.float64]:
        return vec - 2.0 * np.einsum("ij,ij->i", vec, nrm)[:, None] * nrm

    attempt(mirror(d0), mirror(v0), mirror(m0), towards)
    # 2. turn by increasing angles, random side first
    side = np.where(rng.random(bad) < 0.5, 1.0, -1.0)
    everyone = np.ones(bad.size, dtype=bool)
    for deg in _ROTATIONS_DEG:
        for sgn in (1.0, -1.0):
            ang = np.deg2rad(deg) * side * sgn
            attempt(_rotate(d0, ang), _rotate(v0, ang), _rotate(m0, ang), everyone)
    attempt(-d0, -v0, -m0, everyone)
    # 3. stay put this step and reverse
    rest = bad[pending]
    disp[rest] = 0.0
    vel[rest] = -v0[pending]
    mu[rest] = -m0[pending]
    return bad


def _check_times(times_s: ArrayLike) -> NDArray[np.float64]:
    t = np.asarray(times_s, dtype=float).ravel()
    if t.size < 1 or not np.all(np.isfinite(t)):
        raise MuteError("whale track times must be at least one finite value (s)")
    if np.any(np.diff(t) <= 0.0):
        raise MuteError("whale track times must be strictly increasing (s)")
    return t


def simulate_tracks(
    initial: WhaleStates,
    times_s: ArrayLike,
    model: MotionModel,
    habitat: Habitat | None,
    seed: int = 0,
) -> WhaleTracks:
    """Tracks of ``initial`` whales at ``times_s`` (s; the first time is the start) under ``model``.

    Vectorised over whales; deterministic for a ``seed``. With ``habitat`` the
    start positions must be valid water and every step avoids the coast;
    ``habitat=None`` simulates unconstrained motion (depths stay at the
    preferred depth).
    """
    return simulate_track_groups([initial], times_s, model, habitat, [seed])[0]


def simulate_track_groups(
    initials: list[WhaleStates],
    times_s: ArrayLike,
    model: MotionModel,
    habitat: Habitat | None,
    seeds: list[int],
) -> list[WhaleTracks]:
    """:func:`simulate_tracks` of several groups of whales at once, each with its own seed.

    Group ``g`` gets exactly ``simulate_tracks(initials[g], times_s, model, habitat, seeds[g])``
    (its own random streams, in the same order), in one vectorised pass: how an ensemble of
    whale draws is moved.
    """
    if len(initials) != len(seeds) or not initials:
        raise MuteError("need one seed per group of whales, and at least one group")
    sizes = [g.n for g in initials]
    initial = WhaleStates(
        x_m=np.concatenate([np.atleast_1d(np.asarray(g.x_m, float)) for g in initials]),
        y_m=np.concatenate([np.atleast_1d(np.asarray(g.y_m, float)) for g in initials]),
        depth_m=np.concatenate([np.atleast_1d(np.asarray(g.depth_m, float)) for g in initials]),
    )
    t = _check_times(times_s)
    n, nt = initial.n, t.size
    if n < 1:
        raise MuteError("need at least one whale")
    p = initial.xy_m.astype(float).copy()
    pref = np.asarray(initial.depth_m, dtype=float).ravel()
    if habitat is not None:
        ok = habitat.valid_points(p[:, 0], p[:, 1])
        if not ok.all():
            lat, lon = utm_to_latlon(p[~ok, 0], p[~ok, 1])
            where = ", ".join(
                f"{i + 1} ({la:.5f}, {lo:.5f})"
                for i, la, lo in zip(np.flatnonzero(~ok)[:5], lat[:5], lon[:5], strict=True)
            )
            raise MuteError(
                f"whale(s) {where} not in water at least {habitat.min_seabed_m:g} m deep "
                "(land, shallow or off the grid)"
            )
    rng = _Streams([_rng(seed, 2) for seed in seeds], sizes)
    xy = np.empty((n, nt, 2))
    vel_out = np.zeros((n, nt, 2))
    avoided = np.zeros((n, nt), dtype=np.bool_)
    xy[:, 0] = p
    if isinstance(model, LinearMotion):
        vel = rng.velocity(model.speed)
        mu = np.zeros_like(vel)
    elif isinstance(model, OUMotion):
        mu = model.drift_fraction * rng.velocity(model.speed)
        vel = mu + model.sigma_m_s * rng.normal_pairs(n)
    else:
        vel = np.zeros((n, 2))
        mu = np.zeros_like(vel)
    vel_out[:, 0] = vel
    if not isinstance(model, StaticMotion):
        for k in range(1, nt):
            dt = float(t[k] - t[k - 1])
            if isinstance(model, LinearMotion):
                disp = vel * dt
            else:
                vel, disp = _ou_step(vel, mu, dt, model, rng)
            if habitat is not None:
                changed = _avoid(habitat, p, disp, vel, mu, rng)
                avoided[changed, k] = True
            p = p + disp
            xy[:, k] = p
            vel_out[:, k] = vel
    else:
        xy[:] = p[:, None, :]
    if habitat is not None:
        depth = depth_over_seabed(pref[:, None], habitat.seabed_m(xy[..., 0], xy[..., 1]))
    else:
        depth = np.repeat(pref[:, None], nt, axis=1)
    bounds = rng.bounds
    events = avoided.sum(axis=1).astype(np.int64)
    return [
        WhaleTracks(
            times_s=t.copy() if g else t,
            xy_m=xy[a:b],
            depth_m=depth[a:b],
            velocity_m_s=vel_out[a:b],
            motion=model.name,
            avoidance_events=events[a:b],
            info={"motion": motion_summary(model), "seed": int(seed)},
            avoided=avoided[a:b],
        )
        for g, (a, b, seed) in enumerate(zip(bounds[:-1], bounds[1:], seeds, strict=True))
    ]
