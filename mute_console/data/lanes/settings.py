"""Lane construction settings: the lanes file, its version, the berth and the gap-path costs (m, deg, NM)."""

from __future__ import annotations

from dataclasses import dataclass

from shapely.geometry import Point

from mute_console.data.geo import lonlat_to_utm

LANES_FILE = "lanes/cfr167_excerpts.json"
LANES_VERSION = 3
"""Bump when the lane construction changes, so cached lanes are rebuilt."""


@dataclass(frozen=True)
class LaneSettings:
    """Parameters of the lane completion (m, deg)."""

    berth_lat: float = 49.2905
    berth_lon: float = -123.0900
    berth_name: str = "Port of Vancouver: Vancouver Harbour off Centerm / Ballantyne"
    route_min_depth_m: float = 10.0
    """Cells shallower than this (m) are impassable for the gap paths."""
    deep_ref_m: float = 100.0
    """Depth (m) from which water counts as fully 'deep' (no depth penalty)."""
    depth_weight: float = 3.0
    """Extra cost per metre travelled in very shallow water (dimensionless)."""
    shore_ref_m: float = 1000.0
    """Distance from land (m) below which a proximity penalty applies."""
    shore_weight: float = 2.0
    """Extra cost per metre travelled right next to land (dimensionless)."""
    gap_half_width_m: float | None = None
    """Half width (m) of the completed corridor; None = half the known scheme width at the gap ends."""
    crop_margin_m: float = 15_000.0
    """Margin (m) around a gap's end points of the grid window searched."""
    check_step_m: float = 50.0
    """Spacing (m) of the samples used to check a smoothed path stays in deep water."""
    offing_nm: float = 8.0
    """Open-sea leg (NM) beyond the western end of the JdF scheme, on the lane's final heading."""


DEFAULT_LANES = LaneSettings()


def berth_point(settings: LaneSettings = DEFAULT_LANES) -> Point:
    """The departure berth as a UTM point (m)."""
    x, y = lonlat_to_utm(settings.berth_lon, settings.berth_lat)
    return Point(float(x), float(y))
