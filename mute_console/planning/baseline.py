"""Synthetic baseline voyages along a track, with a realistic commercial speed profile.

The paper's AIS tracks (Star Kirkenes, Okiana) are not public, so the baseline
for C1/C2 is synthesised: the ship follows the lane centreline and its speed
profile has the three features of an outbound deep-sea voyage from Vancouver:

1. **Departure**: the ship leaves port slowly (``port_speed_kn``) and
   accelerates linearly to cruise over the first ``port_ramp_nm``.
2. **Cruise**: a steady speed, solved so that the voyage covers exactly the
   scenario's TDT in its ETA.
3. **Slow zones**: e.g. the pilot disembarkation off Victoria, where the ship
   slows to ``speed_kn`` within ``half_width_nm`` of the zone centre, with
   linear ramps of ``ramp_nm`` either side.
4. **The ECHO slowdown** (``baseline.echo_slowdown``, :mod:`.echo_slowdown`):
   in season, the ship holds its class's ECHO target speed through Haro Strait
   and Boundary Pass, ramping to and from it over ``transition_nm``.

Every voyage made here is labelled ``synthetic=True``; its label and
``notes["echo_slowdown"]`` say whether the ECHO slowdown is in it and why.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba as nb
import numpy as np
import shapely
from numpy.typing import NDArray

from mute_console.data.environment import Environment, point_xy
from mute_console.errors import MuteError
from mute_console.planning.echo_slowdown import SlowdownDecision, decide, zone_intervals_nm
from mute_console.scenario import Scenario
from mute_console.voyage import NM_M, Voyage

if TYPE_CHECKING:
    from mute_console.data.ais_fixes import AisReader


@dataclass(frozen=True)
class SlowZone:
    """A stretch of track where the ship slows down (e.g. a pilot station)."""

    along_nm: float
    """Along-track position of the zone centre (NM from departure)."""
    speed_kn: float
    """Speed inside the zone (kn)."""
    half_width_nm: float = 1.0
    ramp_nm: float = 2.0
    name: str = ""


@dataclass(frozen=True)
class SpeedProfileShape:
    """The shape of a commercial speed profile (see module docstring)."""

    port_speed_kn: float = 6.0
    port_ramp_nm: float = 6.0
    slow_zones: tuple[SlowZone, ...] = ()

    def zone_arrays(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The slow zones as arrays: centre (NM), speed (kn), half width (NM), ramp (NM)."""
        z = self.slow_zones
        return (
            np.array([q.along_nm for q in z], dtype=np.float64),
            np.array([q.speed_kn for q in z], dtype=np.float64),
            np.array([q.half_width_nm for q in z], dtype=np.float64),
            np.array([q.ramp_nm for q in z], dtype=np.float64),
        )

    def limit_kn(self, along_nm: float, speed_max_kn: float) -> float:
        """The speed cap (kn) at ``along_nm`` (NM): the port ramp and every slow zone's."""
        c, v, h, r = self.zone_arrays()
        return float(
            _cap_kn(float(along_nm), self.port_speed_kn, self.port_ramp_nm, speed_max_kn, c, v, h, r)
        )


@nb.njit(cache=True)
def _cap_kn(
    along_nm: float,
    port_speed_kn: float,
    port_ramp_nm: float,
    speed_max_kn: float,
    centre_nm: NDArray[np.float64],
    speed_kn: NDArray[np.float64],
    half_width_nm: NDArray[np.float64],
    ramp_nm: NDArray[np.float64],
) -> float:
    """The speed cap (kn) at ``along_nm`` (NM): linear from the port speed to ``speed_max_kn`` over the
    port ramp, and within each slow zone its speed, rising 40 kn per ramp length outside it."""
    cap = port_speed_kn + (speed_max_kn - port_speed_kn) * along_nm / max(port_ramp_nm, 1e-9)
    for z in range(centre_nm.size):
        outside = max(abs(along_nm - centre_nm[z]) - half_width_nm[z], 0.0)
        cap = min(cap, speed_kn[z] + outside * (40.0 / max(ramp_nm[z], 1e-9)))
    return cap


@nb.njit(cache=True)
def _sail(
    cruise_kn: float,
    port_speed_kn: float,
    port_ramp_nm: float,
    centre_nm: NDArray[np.float64],
    speed_kn: NDArray[np.float64],
    half_width_nm: NDArray[np.float64],
    ramp_nm: NDArray[np.float64],
    n_legs: int,
    dt_s: float,
    v_min: float,
    v_max: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Leg speeds (kn) at ``cruise_kn`` under the caps, and the distance sailed (NM) at each leg end."""
    speeds = np.empty(n_legs)
    along = np.zeros(n_legs + 1)
    for i in range(n_legs):
        cap = _cap_kn(
            along[i], port_speed_kn, port_ramp_nm, v_max, centre_nm, speed_kn, half_width_nm, ramp_nm
        )
        v = min(cruise_kn, cap)
        speeds[i] = min(max(v, v_min), v_max)
        along[i + 1] = along[i] + speeds[i] * dt_s / 3600.0
    return speeds, along


def _simulate(
    cruise_kn: float, shape: SpeedProfileShape, n_legs: int, dt_s: float, v_min: float, v_max: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    c, v, h, r = shape.zone_arrays()
    return _sail(
        float(cruise_kn), float(shape.port_speed_kn), float(shape.port_ramp_nm), c, v, h, r,
        int(n_legs), float(dt_s), float(v_min), float(v_max),
    )  # fmt: skip


def synthesise_baseline(
    track_xy_m: NDArray[np.float64],
    tdt_nm: float,
    eta_h: float,
    n_legs: int,
    speed_min_kn: float,
    speed_max_kn: float,
    shape: SpeedProfileShape | None = None,
    label: str = "baseline (synthetic)",
) -> Voyage:
    """A synthetic voyage along the polyline ``track_xy_m`` (m) covering ``tdt_nm`` in ``eta_h``.

    Raises :class:`MuteError` naming the mean speed needed when the ETA
    cannot be met within the speed bounds, or when the track is shorter
    than the TDT.
    """
    shape = shape or SpeedProfileShape(port_speed_kn=speed_min_kn)
    needed = tdt_nm / eta_h
    if not speed_min_kn <= needed <= speed_max_kn:
        raise MuteError(
            f"infeasible ETA {eta_h} h: {tdt_nm:.2f} NM needs a mean speed of {needed:.2f} kn, "
            f"outside the speed bounds {speed_min_kn}-{speed_max_kn} kn"
        )
    line = shapely.LineString(track_xy_m)
    if line.length / NM_M < tdt_nm - 1e-3:
        raise MuteError(f"track is {line.length / NM_M:.2f} NM long, shorter than the TDT {tdt_nm:.2f} NM")
    dt_s = eta_h * 3600.0 / n_legs

    lo, hi = speed_min_kn, speed_max_kn
    _, along_hi = _simulate(hi, shape, n_legs, dt_s, speed_min_kn, speed_max_kn)
    if along_hi[-1] < tdt_nm - 1e-6:
        raise MuteError(
            f"infeasible ETA {eta_h} h: with the port and slow-zone speed limits the ship covers at most "
            f"{along_hi[-1]:.2f} NM of {tdt_nm:.2f} NM at {speed_max_kn} kn"
        )
    for _ in range(80):  # distance is monotone in cruise speed: bisection
        mid = 0.5 * (lo + hi)
        _, along = _simulate(mid, shape, n_legs, dt_s, speed_min_kn, speed_max_kn)
        lo, hi = (mid, hi) if along[-1] < tdt_nm else (lo, mid)
    speeds, along = _simulate(hi, shape, n_legs, dt_s, speed_min_kn, speed_max_kn)
    points = shapely.line_interpolate_point(line, along * NM_M)
    xy = shapely.get_coordinates(points)
    times = np.arange(n_legs + 1, dtype=np.float64) * dt_s
    return Voyage(
        times_s=times,
        xy_m=xy,
        speeds_kn=speeds,
        label=label,
        synthetic=True,
        notes={"cruise_kn": f"{hi:.3f}"},
    )


def along_track_nm(
    track_xy_m: NDArray[np.float64], points_xy_m: Sequence[Sequence[float]]
) -> NDArray[np.float64]:
    """Along-track distance (NM) of the projection of each point onto the polyline."""
    line = shapely.LineString(track_xy_m)
    return np.asarray(shapely.line_locate_point(line, shapely.points(np.asarray(points_xy_m))), float) / NM_M


VICTORIA_PILOT_STATION_LATLON: tuple[float, float] = (48.395, -123.390)
"""Approximate position (deg N, deg E) where outbound deep-sea ships drop their BC Coast pilot,
off Brotchie Ledge, Victoria. Used only to place the synthetic baseline's slowdown."""


def scenario_track_xy(scenario: Scenario, env: Environment) -> NDArray[np.float64]:
    """The baseline track (UTM m): the outbound lane centreline from the departure to the destination.

    Both endpoints are projected onto the centreline; if either lies off it, a
    straight connector joins it to its projection.
    """
    cl = env.centreline
    dep = np.array(point_xy(scenario.voyage.departure.lat, scenario.voyage.departure.lon))
    dst = np.array(point_xy(scenario.voyage.destination.lat, scenario.voyage.destination.lon))
    s0 = float(cl.distance_along(dep[0], dep[1]))
    s1 = float(cl.distance_along(dst[0], dst[1]))
    if s1 - s0 < NM_M:
        raise MuteError(
            "voyage.destination must lie downstream of voyage.departure along the outbound lane "
            f"(found {s0 / NM_M:.2f} NM -> {s1 / NM_M:.2f} NM along the centreline)"
        )
    inner = cl.xy[(cl.s > s0) & (cl.s < s1)]
    start = np.column_stack(cl.point_at(s0))
    end = np.column_stack(cl.point_at(s1))
    parts = [start, inner, end]
    if np.hypot(*(dep - start[0])) > 1.0:
        parts.insert(0, dep[None, :])
    if np.hypot(*(dst - end[0])) > 1.0:
        parts.append(dst[None, :])
    return np.vstack(parts)


SYNTHETIC_LABEL = "baseline (synthetic, no ECHO slowdown)"
ECHO_LABEL = "baseline (synthetic, ECHO slowdown)"


def echo_slow_zones(
    decision: SlowdownDecision, track_xy_m: NDArray[np.float64], free_cruise_kn: float, speed_max_kn: float
) -> tuple[SlowZone, ...]:
    """Slow zones for the ECHO slowdown along ``track_xy_m`` (m), one per stretch inside a zone polygon.

    The zone speed is the fleet mean ``p * target + (1 - p) * free_cruise_kn`` (kn); the cap ramps
    linearly from it to ``speed_max_kn`` over ``decision.transition_nm`` either side.
    """
    if not decision.applied or decision.target_kn is None:
        return ()
    p = decision.participation
    target = decision.target_kn
    speed = p * target + (1.0 - p) * max(free_cruise_kn, target)
    rise = max(speed_max_kn - speed, 1e-6)
    ramp = max(decision.transition_nm, 1e-6) * 40.0 / rise  # SlowZone's cap rises 40 kn per ramp_nm
    return tuple(
        SlowZone(0.5 * (a + b), speed, 0.5 * (b - a), ramp, f"ECHO slowdown, {name}")
        for name, a, b in zone_intervals_nm(track_xy_m, decision.zones)
    )


def baseline_voyage(scenario: Scenario, env: Environment, read_ais: AisReader | None = None) -> Voyage:
    """The scenario's baseline voyage (synthetic along the lane centreline; AIS import: see ``ais``).

    A synthetic baseline sails the ECHO slowdown when ``baseline.echo_slowdown`` applies
    (:func:`~mute_console.planning.echo_slowdown.decide`); the label and ``notes`` say so either way.
    ``read_ais`` reads the AIS file of a baseline of kind ``ais`` (``mute_console.io.ais.read_ais``).
    """
    if scenario.baseline.kind != "synthetic":
        from mute_console.planning.ais_baseline import ais_baseline_voyage

        if read_ais is None:
            raise MuteError("baseline kind 'ais' needs an AIS reader (read_ais) to read baseline.ais_file")
        recorded = ais_baseline_voyage(scenario, env, read_ais)
        decision = decide(scenario.baseline.echo_slowdown, scenario.ship.je_class, None, synthetic=False)
        return _with_notes(recorded, recorded.label, {"echo_slowdown": decision.reason})
    track = scenario_track_xy(scenario, env)
    length_nm = float(shapely.LineString(track).length) / NM_M
    ship = scenario.ship
    tdt = scenario.baseline.tdt_nm if scenario.baseline.tdt_nm is not None else length_nm
    if abs(tdt - length_nm) > 0.5:
        raise MuteError(
            f"baseline.tdt_nm {tdt:.2f} NM differs from the centreline distance departure -> destination "
            f"({length_nm:.2f} NM) by more than 0.5 NM; move voyage.destination or fix tdt_nm"
        )
    pilot = point_xy(*VICTORIA_PILOT_STATION_LATLON)
    pilot_nm = float(along_track_nm(track, [pilot])[0])
    zones: tuple[SlowZone, ...] = ()
    if 1.0 < pilot_nm < tdt - 1.0:
        pilot_speed = max(ship.speed_min_kn, min(10.0, ship.speed_max_kn))
        zones = (SlowZone(pilot_nm, pilot_speed, 1.0, 2.0, "Victoria pilot station"),)
    shape = SpeedProfileShape(port_speed_kn=ship.speed_min_kn, port_ramp_nm=6.0, slow_zones=zones)
    args = (track, min(tdt, length_nm), scenario.voyage.eta_h, scenario.voyage.n_legs,
            ship.speed_min_kn, ship.speed_max_kn)  # fmt: skip
    free = synthesise_baseline(*args, shape=shape, label=SYNTHETIC_LABEL)
    decision = decide(scenario.baseline.echo_slowdown, ship.je_class, scenario.voyage.departure_utc)
    echo = echo_slow_zones(decision, track, float(np.max(free.speeds_kn)), ship.speed_max_kn)
    if not echo:
        reason = decision.reason if not decision.applied else f"{decision.reason}; the track misses the zones"
        return _with_notes(free, SYNTHETIC_LABEL, {"echo_slowdown": reason})
    shape = SpeedProfileShape(port_speed_kn=ship.speed_min_kn, port_ramp_nm=6.0, slow_zones=zones + echo)
    try:
        voyage = synthesise_baseline(*args, shape=shape, label=ECHO_LABEL)
    except MuteError as exc:
        raise MuteError(
            f"{exc} (with the ECHO slowdown: {decision.reason}); set baseline.echo_slowdown.mode: off "
            "or allow a longer voyage.eta_h"
        ) from None
    stretches = ", ".join(f"{z.name.removeprefix('ECHO slowdown, ')} {z.along_nm - z.half_width_nm:.1f}-"
                          f"{z.along_nm + z.half_width_nm:.1f} NM" for z in echo)  # fmt: skip
    return _with_notes(
        voyage,
        ECHO_LABEL,
        {
            "echo_slowdown": decision.reason,
            "echo_zone_speed_kn": f"{echo[0].speed_kn:.3f}",
            "echo_stretches": stretches,
            "cruise_kn_without_echo": free.notes["cruise_kn"],
        },
    )


def _with_notes(voyage: Voyage, label: str, notes: dict[str, str]) -> Voyage:
    return Voyage(
        voyage.times_s, voyage.xy_m, voyage.speeds_kn, label, voyage.synthetic, {**voyage.notes, **notes}
    )
