"""The completed lane system: its pieces, route legs, corridor and centreline (UTM m), and its JSON form."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from mute_console.data.coastline import utm_geometry_to_ll
from mute_console.data.lanes.centreline import Centreline
from mute_console.data.lanes.settings import LaneSettings
from mute_console.errors import MuteError

PieceKind = Literal["lane", "separation_zone", "precautionary_area", "gap_corridor"]
Direction = Literal["outbound", "inbound", "other", "both"]


@dataclass
class TSSPiece:
    """One polygon of the lane system (UTM m). ``completed`` = derived here, not in 33 CFR 167."""

    name: str
    section: str
    kind: PieceKind
    direction: Direction
    completed: bool
    polygon: Polygon

    @property
    def polygon_ll(self) -> BaseGeometry:
        """The polygon in lon/lat (deg)."""
        return utm_geometry_to_ll(self.polygon)


@dataclass
class RouteLeg:
    """A stretch of the outbound centreline: along-track start/end (m) and how it was obtained."""

    name: str
    start_m: float
    end_m: float
    completed: bool


@dataclass
class ShippingLanes:
    """The completed lane system: pieces, one corridor polygon and the outbound centreline (UTM m)."""

    pieces: list[TSSPiece]
    corridor: Polygon
    centreline: Centreline
    legs: list[RouteLeg]
    gap_paths: list[LineString]
    settings: LaneSettings
    lane_widths_m: dict[str, float] = field(default_factory=dict)
    loaded_from_cache: bool = False

    @property
    def corridor_ll(self) -> BaseGeometry:
        """Corridor polygon in lon/lat (deg)."""
        return utm_geometry_to_ll(self.corridor)

    @property
    def length_nm(self) -> float:
        """Outbound centreline length (NM)."""
        return self.centreline.length_nm

    @cached_property
    def outbound_corridor(self) -> Polygon:
        """Where an outbound ship may sail (UTM m): the corridor minus separation zones and inbound lanes.

        The completed gap corridors and precautionary areas stay; of what is left,
        the part holding the outbound centreline is returned.
        """
        banned = shapely.union_all(
            [p.polygon for p in self.pieces if p.kind == "separation_zone" or p.direction == "inbound"]
        )
        allowed = shapely.difference(self.corridor, banned)
        if isinstance(allowed, MultiPolygon):
            allowed = max(allowed.geoms, key=lambda g: g.intersection(self.centreline.line).length)
        if not isinstance(allowed, Polygon):
            raise MuteError(f"the outbound corridor is a {allowed.geom_type}, not a polygon")
        return allowed

    @property
    def completed_fraction(self) -> float:
        """Fraction of the centreline length that lies in completed (not regulated) legs."""
        done = sum(leg.end_m - leg.start_m for leg in self.legs if leg.completed)
        return done / max(self.centreline.length_m, 1.0)

    def in_corridor_xy(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """True where UTM point(s) (m) fall inside (or on) the corridor polygon."""
        return np.asarray(
            shapely.intersects_xy(self.corridor, np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        )

    def to_json(self) -> dict[str, Any]:
        """Serialisable form (WKT geometries) for the cache."""
        return {
            "pieces": [
                {
                    "name": p.name,
                    "section": p.section,
                    "kind": p.kind,
                    "direction": p.direction,
                    "completed": p.completed,
                    "wkt": p.polygon.wkt,
                }
                for p in self.pieces
            ],
            "corridor": self.corridor.wkt,
            "centreline": self.centreline.xy.tolist(),
            "legs": [asdict(leg) for leg in self.legs],
            "gap_paths": [g.wkt for g in self.gap_paths],
            "lane_widths_m": self.lane_widths_m,
        }

    @classmethod
    def from_json(cls, doc: dict[str, Any], settings: LaneSettings) -> ShippingLanes:
        """Inverse of :meth:`to_json`."""
        return cls(
            pieces=[
                TSSPiece(
                    name=p["name"],
                    section=p["section"],
                    kind=p["kind"],
                    direction=p["direction"],
                    completed=bool(p["completed"]),
                    polygon=shapely.from_wkt(p["wkt"]),
                )
                for p in doc["pieces"]
            ],
            corridor=shapely.from_wkt(doc["corridor"]),
            centreline=Centreline(doc["centreline"]),
            legs=[RouteLeg(**leg) for leg in doc["legs"]],
            gap_paths=[shapely.from_wkt(g) for g in doc["gap_paths"]],
            settings=settings,
            lane_widths_m={k: float(v) for k, v in doc["lane_widths_m"].items()},
            loaded_from_cache=True,
        )
