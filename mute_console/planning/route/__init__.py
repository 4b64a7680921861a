"""Quiet route planning: exposure cost raster, allowed region and OMPL BIT* on SE(2).

* :func:`exposure_cost_raster` / :class:`CostRaster`: the non-negative
  exposure density r (received intensity at the whales relative to a
  reference level, averaged over whales and time) and its exact integral
  along segments.
* :class:`AllowedRegion`: navigable water inside the lane corridor.
* :func:`plan_route`: BIT* (in sections along the lane) minimising
  ``length_weight x length + integral of r``.
* :func:`route_for_scenario`: all of it for a scenario (or the fixed baseline track).
* :func:`plot_route`: cost raster, route and centreline.
"""

from typing import Any

from mute_console.planning.route.bitstar import (
    DEFAULT_BATCHES,
    DEFAULT_LENGTH_WEIGHT,
    DEFAULT_RESOLUTION_M,
    DEFAULT_SAMPLES_PER_BATCH,
    ExposureObjective,
    RegionMotionValidator,
    RoutePlan,
    plan_route,
    seed_ompl,
    shortcut_path,
    split_sections,
)
from mute_console.planning.route.raster import (
    DEFAULT_CELL_M,
    DEFAULT_MAX_TIMES,
    DEFAULT_REFERENCE_DB,
    CostRaster,
    exposure_cost_raster,
)
from mute_console.planning.route.region import AllowedRegion, RouteEnvironment
from mute_console.planning.route.scenario import (
    cost_raster_for_scenario,
    nominal_speed_kn,
    route_for_scenario,
)

__all__ = [
    "DEFAULT_BATCHES",
    "DEFAULT_CELL_M",
    "DEFAULT_LENGTH_WEIGHT",
    "DEFAULT_MAX_TIMES",
    "DEFAULT_REFERENCE_DB",
    "DEFAULT_RESOLUTION_M",
    "DEFAULT_SAMPLES_PER_BATCH",
    "DEFAULT_SECTION_NM",
    "AllowedRegion",
    "CostRaster",
    "ExposureObjective",
    "RegionMotionValidator",
    "RouteEnvironment",
    "RoutePlan",
    "cost_raster_for_scenario",
    "exposure_cost_raster",
    "nominal_speed_kn",
    "plan_route",
    "plot_route",
    "route_for_scenario",
    "seed_ompl",
    "shortcut_path",
    "split_sections",
]


def __getattr__(name: str) -> Any:
    """``plot_route`` loads matplotlib, so it is imported when first asked for."""
    if name == "plot_route":
        from mute_console.planning.route.figure import plot_route

        return plot_route
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
