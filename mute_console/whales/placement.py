"""Whales for a run: sampled from the sightings KDE or given as fixed points, then moved.

Seeds: one integer seeds both steps through independent streams (placement:
stream 1, motion: stream 2), so changing the motion model never moves the
start positions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from mute_console.data.environment import Environment
from mute_console.data.geo import latlon_to_utm
from mute_console.errors import MuteError
from mute_console.whales.density import WhaleDensity, fit_whale_density
from mute_console.whales.depth import DEFAULT_MAX_DEPTH_M, SRKW_DEPTH, DepthModel, clip_depth
from mute_console.whales.habitat import Habitat
from mute_console.whales.motion import (
    WhaleStates,
    WhaleTracks,
    _rng,
    motion_model,
    simulate_track_groups,
)

if TYPE_CHECKING:
    from mute_console.scenario import FixedWhale, Scenario

_HABITATS: dict[int, tuple[Environment, Habitat]] = {}


def habitat_for(env: Environment) -> Habitat:
    """The default :class:`Habitat` of ``env``, built once per environment object."""
    hit = _HABITATS.get(id(env))
    if hit is None or hit[0] is not env:
        hit = (env, Habitat.from_environment(env))
        _HABITATS[id(env)] = hit
    return hit[1]


def whale_density(env: Environment) -> WhaleDensity:
    """The sightings KDE of ``env`` (cross-validated once, then cached)."""
    return fit_whale_density(env.sightings)


def sample_whales(
    env: Environment,
    n: int,
    seed: int = 0,
    *,
    density: WhaleDensity | None = None,
    depth_model: DepthModel = SRKW_DEPTH,
    max_depth_m: float = DEFAULT_MAX_DEPTH_M,
    habitat: Habitat | None = None,
) -> WhaleStates:
    """``n`` whales placed from the sightings KDE in valid water, depths from ``depth_model``.

    Depths are clipped to ``max_depth_m`` (m) and to the local seabed minus 1 m.
    Deterministic for a ``seed``.
    """
    if n < 1:
        raise MuteError(f"number of whales must be at least 1, got {n}")
    if max_depth_m <= depth_model.min_depth_m:
        raise MuteError(f"maximum whale depth must exceed {depth_model.min_depth_m:g} m, got {max_depth_m:g}")
    density = density or whale_density(env)
    habitat = habitat or habitat_for(env)
    rng = _rng(seed, 1)
    x, y = density.sample_xy(n, rng, habitat.valid_points)
    depth = clip_depth(depth_model.sample(n, rng), habitat.seabed_m(x, y), max_depth_m=max_depth_m)
    return WhaleStates(x_m=x, y_m=y, depth_m=depth)


def fixed_whales(
    points: Sequence[FixedWhale] | Sequence[tuple[float, float, float]], habitat: Habitat
) -> WhaleStates:
    """Whales at given (lat deg, lon deg, depth m); each must be in valid water above the seabed."""
    if not points:
        raise MuteError("need at least one fixed whale")
    rows = [(p.lat, p.lon, p.depth_m) if hasattr(p, "lat") else tuple(p) for p in points]  # type: ignore[union-attr]
    lat, lon, depth = (np.asarray(c, dtype=float) for c in zip(*rows, strict=True))
    x, y = latlon_to_utm(lat, lon)
    ok = habitat.valid_points(x, y)
    seabed = habitat.seabed_m(x, y)
    for i in range(lat.size):
        where = f"fixed whale {i + 1} at ({lat[i]:.5f}, {lon[i]:.5f})"
        if not ok[i]:
            raise MuteError(f"{where} is not in water at least {habitat.min_seabed_m:g} m deep")
        if depth[i] > seabed[i]:
            raise MuteError(f"{where}: depth_m {depth[i]:g} is below the seabed ({seabed[i]:.1f} m)")
    return WhaleStates(x_m=np.atleast_1d(x), y_m=np.atleast_1d(y), depth_m=depth)


def whales_for_scenario(
    scenario: Scenario,
    env: Environment,
    times_s: ArrayLike,
    *,
    max_depth_m: float = DEFAULT_MAX_DEPTH_M,
    density: WhaleDensity | None = None,
    seed: int | None = None,
) -> WhaleTracks:
    """Whale tracks for ``scenario`` at ``times_s`` (s from departure).

    ``whales.source`` fixed: the listed points and depths; kde: ``count``
    whales sampled with ``seed`` (depths clipped to ``max_depth_m``). Motion
    from ``whales.motion``, seeded by ``whales.seed``. ``seed`` replaces
    ``whales.seed`` (another draw of the same whale model: an ensemble member).
    """
    seed = scenario.whales.seed if seed is None else int(seed)
    return whale_draws(scenario, env, times_s, [seed], max_depth_m=max_depth_m, density=density)[0]


def whale_draws(
    scenario: Scenario,
    env: Environment,
    times_s: ArrayLike,
    seeds: Sequence[int],
    *,
    max_depth_m: float = DEFAULT_MAX_DEPTH_M,
    density: WhaleDensity | None = None,
) -> list[WhaleTracks]:
    """One :func:`whales_for_scenario` per whale seed in ``seeds``, moved together in one pass.

    Draw ``k`` is exactly ``whales_for_scenario(..., seed=seeds[k])``: placement (kde) and motion
    both use that seed, so an ensemble's draws do not depend on how many are asked for.
    """
    cfg = scenario.whales
    habitat = habitat_for(env)
    info: dict[str, object] = {"source": cfg.source}
    if cfg.source == "fixed":
        initials = [fixed_whales(cfg.fixed, habitat)] * len(seeds)
    else:
        density = density or whale_density(env)
        initials = [
            sample_whales(env, cfg.count, s, density=density, max_depth_m=max_depth_m, habitat=habitat)
            for s in seeds
        ]
        info["kde"] = density.summary()
        info["depth_model"] = SRKW_DEPTH.summary()
        info["max_depth_m"] = float(max_depth_m)
    motion = motion_model(cfg.motion)
    draws = simulate_track_groups(initials, times_s, motion, habitat, [int(s) for s in seeds])
    for tracks in draws:
        tracks.info.update(info)
    return draws
