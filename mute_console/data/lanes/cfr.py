"""33 CFR 167 sections of the lanes file to polygons (UTM m): the known pieces and the missing lanes beside
the separation zones (steps 1-3 of :mod:`mute_console.data.lanes`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from mute_console.data.geo import lonlat_to_utm
from mute_console.data.lanes.model import Direction, PieceKind, TSSPiece
from mute_console.data.lanes.shapes import (
    Pts,
    lane_beside,
    lane_centre,
    lane_polygon,
    valid_polygon,
)
from mute_console.errors import MuteError


def _section(doc: dict[str, Any], prefix: str) -> dict[str, Any]:
    for key, value in doc.items():
        if key.startswith(prefix) and isinstance(value, dict):
            return value
    raise MuteError(f"lanes file has no section {prefix} (33 CFR 167)")


def _part(sec: dict[str, Any], key: str) -> list[list[float]]:
    if key in sec:
        return sec[key]
    for k, v in sec.items():
        if k.startswith(f"{key}_"):
            return v
    raise MuteError(f"lanes file: part {key!r} missing in a 33 CFR 167 section")


def cfr_points_to_utm(raw: Sequence[Sequence[float]]) -> Pts:
    """``[lat_deg, lat_min, lon_deg, lon_min]`` rows (N/W) to an (n, 2) array of UTM x, y (m)."""
    a = np.asarray(raw, dtype=float)
    if a.ndim != 2 or a.shape[1] != 4:
        raise MuteError("lanes file: each point must be [lat_deg, lat_min, lon_deg, lon_min]")
    lat = a[:, 0] + a[:, 1] / 60.0
    lon = -(a[:, 2] + a[:, 3] / 60.0)
    x, y = lonlat_to_utm(lon, lat)
    return np.column_stack([x, y])


@dataclass
class KnownPieces:
    pieces: list[TSSPiece]
    outbound_centres: dict[str, Pts]
    widths: dict[str, float]
    gap_points: dict[str, Pts]
    scheme_widths: dict[str, float]


def build_known_pieces(doc: dict[str, Any]) -> KnownPieces:
    P = cfr_points_to_utm
    pieces: list[TSSPiece] = []
    centres: dict[str, Pts] = {}
    widths: dict[str, float] = {}

    def add(
        name: str, section: str, kind: PieceKind, direction: Direction, poly: Polygon, done: bool = False
    ) -> None:
        pieces.append(TSSPiece(name, section, kind, direction, done, poly))

    # 167.1311 Strait of Juan de Fuca, western part (outbound = north-westbound lane, north side).
    s = _section(doc, "167.1311")
    sep = P(_part(s, "sep_zone"))
    nw_outer, se_outer = P(_part(s, "NW_bound_lane_outer")), P(_part(s, "SE_bound_lane_outer"))
    sep_s, sep_n = sep[:4], sep[4:]  # south edge W->E, north edge E->W
    add("JdF west separation zone", "167.1311", "separation_zone", "both", valid_polygon(sep))
    add("JdF west north-westbound lane", "167.1311", "lane", "outbound", lane_polygon(nw_outer, sep_n))
    add("JdF west south-eastbound lane", "167.1311", "lane", "inbound", lane_polygon(se_outer, sep_s))
    centres["jdf_west"] = lane_centre(nw_outer, sep_n, step_m=500.0)
    widths["jdf_west_end"] = float(np.hypot(*(nw_outer[-1] - sep_n[-1])))  # lane width at 125 W

    # 167.1313 Juan de Fuca, northern part (Victoria approach): outbound = southbound lane, west side.
    s = _section(doc, "167.1313")
    sep13 = P(_part(s, "sep_zone"))
    sb_outer, nb_outer = P(_part(s, "SB_lane_outer")), P(_part(s, "NB_lane_outer"))
    add("Victoria approach separation zone", "167.1313", "separation_zone", "both", valid_polygon(sep13))
    add(
        "Victoria approach southbound lane",
        "167.1313",
        "lane",
        "outbound",
        lane_polygon(sb_outer, sep13[[0, 1]]),
    )
    add(
        "Victoria approach northbound lane",
        "167.1313",
        "lane",
        "inbound",
        lane_polygon(nb_outer, sep13[[3, 2]]),
    )
    centres["victoria"] = lane_centre(sb_outer, sep13[[0, 1]])

    # 167.1314 Juan de Fuca, eastern part (to Puget Sound): not on the Vancouver route.
    s = _section(doc, "167.1314")
    sep14 = P(_part(s, "sep_zone"))
    wb_outer, eb_outer = P(_part(s, "WB_lane_outer")), P(_part(s, "EB_lane_outer"))
    add("JdF east separation zone", "167.1314", "separation_zone", "other", valid_polygon(sep14))
    add("JdF east westbound lane", "167.1314", "lane", "other", lane_polygon(wb_outer, sep14[[0, 1]]))
    add("JdF east eastbound lane", "167.1314", "lane", "other", lane_polygon(eb_outer, sep14[[2, 3]]))

    # Junction of 1311/1313/1314 (167.1312 is not in the excerpt): hull of the adjoining lane ends.
    junction_pts = np.vstack(
        [
            sb_outer[-1],
            sep13[[1, 2]],
            nb_outer[-1],
            nw_outer[0],
            sep[[3, 4]],
            se_outer[-1],
            wb_outer[-1],
            sep14[[1, 2]],
            eb_outer[0],
        ]
    )
    junction = shapely.convex_hull(shapely.multipoints(junction_pts))
    if not isinstance(junction, Polygon):
        raise MuteError("the JdF lane ends do not span an area")
    add(
        "JdF junction area (hull of lane ends)",
        "167.1312*",
        "precautionary_area",
        "both",
        junction,
        done=True,
    )

    # 167.1331 Haro Strait and Boundary Pass, parts (a)-(f).
    s = _section(doc, "167.1331")
    v_area = valid_polygon(P(_part(s, "a")))
    b = P(_part(s, "b"))  # south edge b0..b2 (W->E), north edge b3..b5 (E->W)
    c_outer, d_outer = P(_part(s, "c")), P(_part(s, "d"))
    di = P(_part(s, "e"))[:4]  # DI precautionary area; e0 SW, e1 SE, e2 NE, e3 NW corner
    f = P(_part(s, "f"))  # partial zone: F0-F1-F2 east edge (S->N), F3 north tip, F4 south-west
    add("Precautionary area V (Victoria)", "167.1331(a)", "precautionary_area", "both", v_area)
    add("Haro south separation zone", "167.1331(b)", "separation_zone", "both", valid_polygon(b))
    add("Haro south eastbound lane", "167.1331(c)", "lane", "inbound", lane_polygon(c_outer, b[:3]))
    add("Haro south westbound lane", "167.1331(d)", "lane", "outbound", lane_polygon(d_outer, b[3:]))
    add(
        "Precautionary area DI (Discovery Island)",
        "167.1331(e)",
        "precautionary_area",
        "both",
        valid_polygon(di),
    )
    f_zone = valid_polygon(f)
    add("Haro Strait separation zone (partial)", "167.1331(f)", "separation_zone", "both", f_zone)
    centres["haro_south"] = lane_centre(d_outer, b[3:])
    haro_out_edge = f[[3, 4]]  # west edge, N -> S (southbound = outbound)
    haro_in_edge = f[[0, 1, 2]]  # east edge, S -> N
    poly, haro_out_outer, w = lane_beside(haro_out_edge, f_zone, di[3])
    add("Haro Strait southbound lane (completed)", "167.1331(f)*", "lane", "outbound", poly, done=True)
    widths["haro_southbound"] = w
    centres["haro"] = lane_centre(haro_out_outer, haro_out_edge)
    poly, haro_in_outer, w = lane_beside(haro_in_edge, f_zone, di[2])
    add("Haro Strait northbound lane (completed)", "167.1331(f)*", "lane", "inbound", poly, done=True)
    widths["haro_northbound"] = w

    # 167.1332 Strait of Georgia, parts (a)-(f).
    s = _section(doc, "167.1332")
    gs = valid_polygon(P(_part(s, "a")))
    bg = P(_part(s, "b"))  # NE edge bg0->bg1 (SE->NW), SW edge bg2->bg3 (NW->SE)
    cg_outer, dg_outer = P(_part(s, "c")), P(_part(s, "d"))
    pr = P(_part(s, "e"))  # PR area: pr0 S, pr1 E, pr2 N, pr3 W corner
    fg = P(_part(s, "f"))  # NE edge fg0->fg1 (SE->NW), SW edge fg2->fg3 (NW->SE)
    add("Precautionary area GS (Boundary Pass east)", "167.1332(a)", "precautionary_area", "both", gs)
    add("Georgia south separation zone", "167.1332(b)", "separation_zone", "both", valid_polygon(bg))
    add(
        "Georgia south north-westbound lane",
        "167.1332(c)",
        "lane",
        "inbound",
        lane_polygon(cg_outer, bg[[0, 1]]),
    )
    add(
        "Georgia south south-eastbound lane",
        "167.1332(d)",
        "lane",
        "outbound",
        lane_polygon(dg_outer, bg[[2, 3]]),
    )
    add(
        "Precautionary area PR (Point Roberts)",
        "167.1332(e)",
        "precautionary_area",
        "both",
        valid_polygon(pr),
    )
    fg_zone = valid_polygon(fg)
    add("Georgia north separation zone", "167.1332(f)", "separation_zone", "both", fg_zone)
    centres["georgia_south"] = lane_centre(dg_outer, bg[[2, 3]])
    sog_out_edge = fg[[2, 3]]  # SW edge NW -> SE (south-eastbound = outbound)
    sog_in_edge = fg[[0, 1]]  # NE edge SE -> NW
    poly, sog_out_outer, w = lane_beside(sog_out_edge, fg_zone, pr[3])
    add("Georgia north south-eastbound lane (completed)", "167.1332(f)*", "lane", "outbound", poly, done=True)
    widths["georgia_southeastbound"] = w
    centres["georgia_north"] = lane_centre(sog_out_outer, sog_out_edge)
    poly, sog_in_outer, w = lane_beside(sog_in_edge, fg_zone, pr[2])
    add("Georgia north north-westbound lane (completed)", "167.1332(f)*", "lane", "inbound", poly, done=True)
    widths["georgia_northwestbound"] = w

    # Full scheme widths where the gaps start/end (outer line to outer line), for the gap corridors.
    scheme_widths = {
        "georgia_north_end": float(np.hypot(*(sog_out_outer[0] - sog_in_outer[-1]))),
        "georgia_south_end": float(np.hypot(*(dg_outer[-1] - cg_outer[0]))),
        "haro_north_end": float(np.hypot(*(haro_out_outer[0] - haro_in_outer[-1]))),
    }
    gap_points = {
        "georgia_north_entry": centres["georgia_north"][0],
        "georgia_south_exit": centres["georgia_south"][-1],
        "haro_north_entry": centres["haro"][0],
    }
    return KnownPieces(pieces, centres, widths, gap_points, scheme_widths)
