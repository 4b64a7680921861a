"""What a quieter voyage costs: optimal J_s and a fuel / CO2 estimate against the ETA.

For each ETA of a grid the voyage is planned as ``mute plan --optimizer dp`` at
that ETA (the exact DP; same baseline, whales, tables and exposure code), on the
route planned at the scenario's own ETA (for a fixed-route scenario that is the
route ``mute plan`` sails at any ETA, so each point *is* ``mute plan``'s answer).
An ETA the ship cannot make within its speed bounds, or whose baseline cannot
be built, is reported infeasible with the reason.

Fuel and CO2 (an estimate). Propulsion power follows the admiralty formula
``P = D^(2/3) v^3 / C`` (kW; D displacement in t, v in kn, C the admiralty
coefficient), so the fuel of a voyage is ``SFOC * sum_i P(v_i) t_i``, i.e.
proportional to ``sum v^2 x distance``. Defaults, stated as class defaults and
not the ship's data: D = 1.025 t/m^3 * Cb * L * (L / 6.5) * draught, with the block
coefficient Cb by JE class (:data:`BLOCK_COEFFICIENT`); C = 500 t^(2/3) kn^3/kW
(a usual value for cargo ships); SFOC 190 g/kWh (a slow-speed two-stroke on heavy
fuel oil); CO2 3.114 t per t of fuel (the IMO carbon factor of HFO, MEPC.308(73)).
Only the ratios between voyages of one ship are meaningful.

Knee (the Kneedle idea, Satopaa et al. 2011, "Finding a 'Kneedle' in a
Haystack", ICDCS workshops): with ETA and optimal J_s of the feasible points
both scaled to [0, 1], the knee is the point farthest below the straight line
from the earliest to the latest ETA: the ETA beyond which each further hour
buys markedly less quiet. None when fewer than three points are feasible, when
the optimal J_s varies by less than :data:`FLAT_DB` over them (a flat curve has
no knee: the optimiser's spread would pick one at random), when J_s rises by
more than :data:`FLAT_DB` from one ETA to a later one (Kneedle needs a monotone
curve), or when no point lies below the line.

Moving whales: every ETA samples the whales' motion on its own time grid (as
``mute plan`` at that ETA does), and the tracks differ between grids, so for
the M2 cases the curve mixes whale realisations and the baseline's J_s jumps
too; the gap to the baseline at each ETA is the comparable figure.

An ETA whose synthetic baseline cannot be built (e.g. with the ECHO slowdown
the baseline cannot make a short ETA) is reported infeasible too: the point
compares the two voyages.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mute_console.errors import MuteError
from mute_console.voyage import Voyage

if TYPE_CHECKING:
    from mute_console.acoustics.tl_field import TransmissionLossField
    from mute_console.data.environment import Environment
    from mute_console.planning.plan import Plan
    from mute_console.scenario import Scenario

SEAWATER_T_M3 = 1.025
BEAM_RATIO = 6.5
"""L / B of the displacement default (-)."""
ADMIRALTY_COEFFICIENT = 500.0
"""C in P = D^(2/3) v^3 / C (t^(2/3) kn^3 / kW): a class default, not a sea-trial value."""
SFOC_G_KWH = 190.0
"""Specific fuel oil consumption (g/kWh)."""
CO2_PER_FUEL = 3.114
"""t CO2 per t of heavy fuel oil (IMO MEPC.308(73) carbon factor)."""
BLOCK_COEFFICIENT: dict[str, float] = {
    "container": 0.65,
    "vehicle_carrier": 0.62,
    "cruise": 0.65,
    "passenger": 0.60,
    "bulker": 0.82,
    "tanker": 0.82,
    "other": 0.70,
}
"""Cb by JE class (-); classes not listed: 0.55 (small craft, tugs, naval)."""
MAX_POINTS = 200
FLAT_DB = 0.5
"""A J_s range below this (dB) over the feasible ETAs is a flat curve: no knee."""


@dataclass(frozen=True)
class FuelModel:
    """The admiralty-coefficient fuel estimate of one ship (see the module doc)."""

    displacement_t: float
    admiralty: float = ADMIRALTY_COEFFICIENT
    sfoc_g_kwh: float = SFOC_G_KWH

    @classmethod
    def for_ship(cls, je_class: str, length_m: float, draft_m: float) -> FuelModel:
        cb = BLOCK_COEFFICIENT.get(je_class, 0.55)
        return cls(SEAWATER_T_M3 * cb * length_m * (length_m / BEAM_RATIO) * draft_m)

    def power_kw(self, speed_kn: np.ndarray) -> np.ndarray:
        return self.displacement_t ** (2.0 / 3.0) * np.asarray(speed_kn, float) ** 3 / self.admiralty

    def fuel_t(self, voyage: Voyage) -> float:
        """Fuel for the voyage (t): SFOC * sum P(v_i) * t_i."""
        hours = np.diff(voyage.times_s) / 3600.0
        return float(np.sum(self.power_kw(voyage.speeds_kn) * hours)) * self.sfoc_g_kwh * 1e-6

    def describe(self) -> dict[str, Any]:
        return {
            "formula": "fuel = SFOC * sum_i D^(2/3) v_i^3 / C * t_i (admiralty coefficient; an estimate)",
            "displacement_t": self.displacement_t,
            "admiralty_coefficient": self.admiralty,
            "sfoc_g_kwh": self.sfoc_g_kwh,
            "co2_t_per_t_fuel": CO2_PER_FUEL,
        }


@dataclass(frozen=True)
class TradeoffPoint:
    """One ETA: the optimal and baseline J_s (dB re 1 uPa^2 h) and fuel / CO2 estimates (t)."""

    eta_h: float
    feasible: bool
    reason: str = ""
    j_s_db: float | None = None
    baseline_j_s_db: float | None = None
    fuel_t: float | None = None
    baseline_fuel_t: float | None = None
    co2_t: float | None = None
    baseline_co2_t: float | None = None
    mean_speed_kn: float | None = None
    scenario_eta: bool = False


@dataclass(frozen=True)
class Tradeoff:
    scenario: str
    scenario_eta_h: float
    route_nm: float
    points: tuple[TradeoffPoint, ...]
    knee: TradeoffPoint | None
    fuel_model: FuelModel
    propagation: str
    notes: dict[str, str] = field(default_factory=dict)
    plans: dict[float, Plan] = field(default_factory=dict, repr=False, compare=False)
    """The plan of each feasible ETA (h), for showing a point (not in :meth:`to_dict`)."""

    def feasible(self) -> list[TradeoffPoint]:
        return [p for p in self.points if p.feasible]

    def to_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "scenario_eta_h": self.scenario_eta_h,
            "route_nm": self.route_nm,
            "optimizer": "dp",
            "propagation": self.propagation,
            "points": [asdict(p) for p in self.points],
            "knee": None if self.knee is None else asdict(self.knee),
            "knee_method": "Kneedle: farthest point below the chord, ETA and J_s scaled to [0, 1]",
            "fuel_model": self.fuel_model.describe(),
            "units": {"eta_h": "h", "j_s_db": "dB re 1 uPa^2 h", "fuel_t": "t", "co2_t": "t"},
            "notes": dict(self.notes),
        }


def eta_grid(start_h: float, stop_h: float, step_min: float) -> list[float]:
    """ETAs from ``start_h`` to ``stop_h`` (h, both included when on the grid) every ``step_min`` min."""
    if not (math.isfinite(start_h) and math.isfinite(stop_h) and start_h > 0 and stop_h >= start_h):
        raise MuteError(f"--eta-range: need 0 < H0 <= H1, got {start_h:g} {stop_h:g} h")
    if not step_min > 0:
        raise MuteError(f"--step-min must be > 0 min, got {step_min:g}")
    n = math.floor((stop_h - start_h) * 60.0 / step_min + 1e-9) + 1
    if n > MAX_POINTS:
        raise MuteError(
            f"--eta-range {start_h:g}-{stop_h:g} h every {step_min:g} min is {n} ETAs, more than {MAX_POINTS}"
        )
    return [round(start_h + i * step_min / 60.0, 9) for i in range(n)]


def knee_point(points: list[TradeoffPoint]) -> TradeoffPoint | None:
    """The Kneedle knee of the feasible points' J_s against ETA (see the module doc)."""
    pts = sorted((p for p in points if p.feasible and p.j_s_db is not None), key=lambda p: p.eta_h)
    if len(pts) < 3:
        return None
    x = np.array([p.eta_h for p in pts])
    y = np.array([float(p.j_s_db) for p in pts])  # type: ignore[arg-type]
    if np.ptp(x) <= 0 or np.ptp(y) < FLAT_DB or np.any(np.diff(y) > FLAT_DB):
        return None
    xn = (x - x[0]) / (x[-1] - x[0])
    yn = (y - y.min()) / np.ptp(y)
    chord = yn[0] + (yn[-1] - yn[0]) * xn
    below = chord - yn
    k = int(np.argmax(below))
    return pts[k] if below[k] > 1e-9 else None


def _point(plan: Plan, fuel: FuelModel, scenario_eta: bool) -> TradeoffPoint:
    f, fb = fuel.fuel_t(plan.optimal), fuel.fuel_t(plan.baseline)
    return TradeoffPoint(
        eta_h=plan.optimal.eta_h,
        feasible=True,
        j_s_db=plan.optimal_exposure.j_s_db,
        baseline_j_s_db=plan.baseline_exposure.j_s_db,
        fuel_t=f,
        baseline_fuel_t=fb,
        co2_t=f * CO2_PER_FUEL,
        baseline_co2_t=fb * CO2_PER_FUEL,
        mean_speed_kn=plan.optimal.tdt_nm / plan.optimal.eta_h,
        scenario_eta=scenario_eta,
    )


def scenario_at_eta(scenario: Scenario, eta_h: float) -> Scenario:
    """``scenario`` with another ETA (validated: an impossible ETA is a one-line MuteError)."""
    from mute_console.scenario import parse_scenario

    doc = scenario.model_dump(mode="json")
    doc["voyage"]["eta_h"] = float(eta_h)
    return parse_scenario(doc, source=f"{scenario.name} at ETA {eta_h:g} h", path=scenario.path)


def eta_tradeoff(
    scenario: Scenario,
    etas_h: list[float],
    env: Environment | None = None,
    field: TransmissionLossField | None = None,
    *,
    on_progress: Callable[[float, str], None] | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> Tradeoff:
    """Plan ``scenario`` with the DP at each ETA of ``etas_h`` (h) and at its own ETA (see the module doc)."""
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.data.environment import load_environment
    from mute_console.planning.plan import PlanCancelled, plan_scenario

    env = env or load_environment()
    field = field or field_by_name("auto", scenario.environment.source_depth_m)
    fuel = FuelModel.for_ship(scenario.ship.je_class, scenario.ship.length_m, scenario.ship.draft_m)
    own = scenario.voyage.eta_h
    etas = sorted({round(float(e), 9) for e in etas_h} | {round(own, 9)})

    def report(i: int, msg: str) -> None:
        if on_progress is not None:
            on_progress(i / (len(etas) + 1), msg)

    report(0, f"planning {scenario.name} at its ETA {own:g} h")
    base = plan_scenario(scenario, env, field, optimizer="dp")
    points: list[TradeoffPoint] = []
    plans: dict[float, Plan] = {}
    for i, eta in enumerate(etas, start=1):
        if cancelled is not None and cancelled():
            raise PlanCancelled("trade-off cancelled")
        if abs(eta - own) < 1e-9:
            points.append(_point(base, fuel, True))
            plans[eta] = base
            continue
        report(i, f"ETA {eta:g} h ({i} of {len(etas)})")
        try:
            sc = scenario_at_eta(scenario, eta)
            plan = plan_scenario(sc, env, field, optimizer="dp", route=base.route)
        except MuteError as exc:
            points.append(TradeoffPoint(eta_h=eta, feasible=False, reason=str(exc)))
            continue
        points.append(_point(plan, fuel, False))
        plans[eta] = plan
    report(len(etas) + 1, "done")
    notes = {
        "route": f"{base.route.planner} route planned at the scenario's ETA, kept for every ETA",
        "fuel": "estimate: admiralty coefficient and class defaults, not the ship's own data",
    }
    return Tradeoff(
        scenario.name, own, base.route.length_nm, tuple(points), knee_point(points), fuel, field.name, notes,
        plans,
    )  # fmt: skip
