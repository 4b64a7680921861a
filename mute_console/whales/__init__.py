"""Southern Resident killer whales: density model (sightings KDE), depth model and motion.

* :func:`fit_whale_density` / :func:`whale_density`: Gaussian KDE of the
  cleaned sightings, bandwidth by grouped cross-validation (m).
* :data:`SRKW_DEPTH`: depth mixture matching Baird et al. (> 70 % in the top
  20 m, occasional dives past 100 m, maximum 201 m).
* :func:`sample_whales`, :func:`fixed_whales`: start states in valid water.
* :func:`simulate_tracks`: static, linear (the paper's) or OU motion with
  coastline avoidance, vectorised over whales.
* :func:`whales_for_scenario`: all of it for a scenario.
"""

from mute_console.whales.density import DEFAULT_BANDWIDTHS_M, WhaleDensity, fit_whale_density
from mute_console.whales.depth import (
    DEFAULT_MAX_DEPTH_M,
    SRKW_DEPTH,
    DepthModel,
    clip_depth,
    depth_over_seabed,
)
from mute_console.whales.habitat import Habitat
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
