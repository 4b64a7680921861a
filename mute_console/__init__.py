"""MUTE console: plan quiet ship voyages through Southern Resident killer whale habitat.

The headless core. It never imports viser or rclpy; the console (``scene/``,
``panels/``) and the ROS 2 bridge are adapters over it. The names below are
its public API; each is imported on first use, so ``import mute_console`` is
cheap. Plan a short variant of a shipped case (run from the project root)::

    import mute_console as mc

    doc = mc.load_scenario("scenarios/C1M1-fixed-route.yaml").model_dump(mode="json")
    doc["voyage"]["n_legs"] = 12  # a quick variant: 12 legs instead of 100
    scenario = mc.parse_scenario(doc, source="C1M1 fixed route, 12 legs")
    field = mc.field_by_name("analytic", scenario.environment.source_depth_m)
    plan = mc.plan_scenario(scenario, field=field, optimizer="dp")
    print(f"J_s {plan.baseline_exposure.j_s_db:.2f} -> {plan.optimal_exposure.j_s_db:.2f} dB re 1 uPa^2 h")
    print("speeds (kn):", plan.optimal.speeds_kn.round(1))
    print("TL fields:", mc.FIELDS.names(), "propagation models:", mc.PROPAGATION_MODELS.names())
    print("source-level models:", mc.SOURCE_LEVEL_MODELS.names())

``examples/07_public_api.py`` runs the same lines.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_PUBLIC: dict[str, tuple[str, str]] = {
    "MuteError": ("mute_console.errors", "MuteError"),
    "Registry": ("mute_console.registry", "Registry"),
    "Scenario": ("mute_console.scenario", "Scenario"),
    "load_scenario": ("mute_console.scenario", "load_scenario"),
    "parse_scenario": ("mute_console.scenario", "parse_scenario"),
    "Environment": ("mute_console.data.environment", "Environment"),
    "load_environment": ("mute_console.data.environment", "load_environment"),
    "plan_scenario": ("mute_console.planning.plan", "plan_scenario"),
    "Plan": ("mute_console.planning.plan", "Plan"),
    "PlanCancelled": ("mute_console.planning.plan", "PlanCancelled"),
    "Voyage": ("mute_console.voyage", "Voyage"),
    "Exposure": ("mute_console.planning.exposure", "Exposure"),
    "RoutePlan": ("mute_console.planning.route", "RoutePlan"),
    "SpeedResult": ("mute_console.planning.speed.result", "SpeedResult"),
    "TransmissionLossField": ("mute_console.acoustics.tl_field", "TransmissionLossField"),
    "field_by_name": ("mute_console.acoustics.tl_field", "field_by_name"),
    "FIELDS": ("mute_console.acoustics.tl_field", "FIELDS"),
    "PROPAGATION_MODELS": ("mute_console.acoustics.propagation", "base.MODELS"),
    "SOURCE_LEVEL_MODELS": ("mute_console.acoustics.source_levels", "MODELS"),
}
"""Public name -> (module, attribute): read on first access (the propagation package registers
every model when imported, so its registry is taken from there)."""

__all__ = [
    "FIELDS",
    "PROPAGATION_MODELS",
    "SOURCE_LEVEL_MODELS",
    "Environment",
    "Exposure",
    "MuteError",
    "Plan",
    "PlanCancelled",
    "Registry",
    "RoutePlan",
    "Scenario",
    "SpeedResult",
    "TransmissionLossField",
    "Voyage",
    "__version__",
    "field_by_name",
    "load_environment",
    "load_scenario",
    "parse_scenario",
    "plan_scenario",
]


def __getattr__(name: str) -> Any:
    try:
        module, attribute = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'mute_console' has no attribute {name!r}") from None
    value: Any = importlib.import_module(module)
    for part in attribute.split("."):
        value = getattr(value, part)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))


if TYPE_CHECKING:
    from mute_console.acoustics.propagation.base import MODELS as PROPAGATION_MODELS
    from mute_console.acoustics.source_levels import MODELS as SOURCE_LEVEL_MODELS
    from mute_console.acoustics.tl_field import FIELDS, TransmissionLossField, field_by_name
    from mute_console.data.environment import Environment, load_environment
    from mute_console.errors import MuteError
    from mute_console.planning.exposure import Exposure
    from mute_console.planning.plan import Plan, PlanCancelled, plan_scenario
    from mute_console.planning.route import RoutePlan
    from mute_console.planning.speed.result import SpeedResult
    from mute_console.registry import Registry
    from mute_console.scenario import Scenario, load_scenario, parse_scenario
    from mute_console.voyage import Voyage
