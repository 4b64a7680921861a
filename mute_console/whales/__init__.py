"""Southern Resident killer whales: density model (sightings KDE), depth model and motion.

* :func:`fit_whale_density` / :func:`whale_density`: Gaussian KDE of the
  cleaned sightings, bandwidth by grouped cross-validation (m).
* :data:`SRKW_DEPTH`: depth mixture matching Baird et al. (> 70 % in the top
  20 m, occasional dives past 100 m, maximum 201 m).
* :func:`sample_whales`, :func:`fixed_whales`: start states in valid water.
* :func:`simulate_tracks`: static, linear (the paper's) or OU motion with
  coastline avoidance, vectorised over whales.
* :func:`whales_for_scenario`: all of it for a scenario.

The names are imported from their modules on first use, so a light submodule (``ids``,
``depth``) does not load the density model's libraries (pandas, xarray, scipy, numba).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mute_console.whales.density import (
        DEFAULT_BANDWIDTHS_M,
        WhaleDensity,
        fit_whale_density,
    )
    from mute_console.whales.depth import (
        DEFAULT_MAX_DEPTH_M,
        SRKW_DEPTH,
        DepthModel,
        clip_depth,
        depth_over_seabed,
    )
    from mute_console.whales.habitat import (
        Habitat,
    )
    from mute_console.whales.motion import (
        MOTION_NAMES,
        SRKW_SPEED,
        LinearMotion,
        MotionModel,
        OUMotion,
        SpeedDistribution,
        StaticMotion,
        WhaleStates,
        WhaleTracks,
        motion_model,
        simulate_track_groups,
        simulate_tracks,
    )
    from mute_console.whales.placement import (
        fixed_whales,
        habitat_for,
        sample_whales,
        whale_density,
        whale_draws,
        whales_for_scenario,
    )

_HOME: dict[str, str] = {
    "DEFAULT_BANDWIDTHS_M": "mute_console.whales.density",
    "WhaleDensity": "mute_console.whales.density",
    "fit_whale_density": "mute_console.whales.density",
    "DEFAULT_MAX_DEPTH_M": "mute_console.whales.depth",
    "SRKW_DEPTH": "mute_console.whales.depth",
    "DepthModel": "mute_console.whales.depth",
    "clip_depth": "mute_console.whales.depth",
    "depth_over_seabed": "mute_console.whales.depth",
    "Habitat": "mute_console.whales.habitat",
    "MOTION_NAMES": "mute_console.whales.motion",
    "SRKW_SPEED": "mute_console.whales.motion",
    "LinearMotion": "mute_console.whales.motion",
    "MotionModel": "mute_console.whales.motion",
    "OUMotion": "mute_console.whales.motion",
    "SpeedDistribution": "mute_console.whales.motion",
    "StaticMotion": "mute_console.whales.motion",
    "WhaleStates": "mute_console.whales.motion",
    "WhaleTracks": "mute_console.whales.motion",
    "motion_model": "mute_console.whales.motion",
    "simulate_track_groups": "mute_console.whales.motion",
    "simulate_tracks": "mute_console.whales.motion",
    "fixed_whales": "mute_console.whales.placement",
    "habitat_for": "mute_console.whales.placement",
    "sample_whales": "mute_console.whales.placement",
    "whale_density": "mute_console.whales.placement",
    "whale_draws": "mute_console.whales.placement",
    "whales_for_scenario": "mute_console.whales.placement",
}
"""Where each public name lives."""

__all__ = [
    "DEFAULT_BANDWIDTHS_M",
    "DEFAULT_MAX_DEPTH_M",
    "MOTION_NAMES",
    "SRKW_DEPTH",
    "SRKW_SPEED",
    "DepthModel",
    "Habitat",
    "LinearMotion",
    "MotionModel",
    "OUMotion",
    "SpeedDistribution",
    "StaticMotion",
    "WhaleDensity",
    "WhaleStates",
    "WhaleTracks",
    "clip_depth",
    "depth_over_seabed",
    "fit_whale_density",
    "fixed_whales",
    "habitat_for",
    "motion_model",
    "sample_whales",
    "simulate_track_groups",
    "simulate_tracks",
    "whale_density",
    "whale_draws",
    "whales_for_scenario",
]


assert sorted(__all__) == sorted(_HOME)


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
