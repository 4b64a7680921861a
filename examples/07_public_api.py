"""07 - The public API: plan a short variant of a shipped case with ``import mute_console as mc``.

The lines of ``main`` are the usage example of ``mute_console``'s module
docstring: load a scenario, make it a 12-leg variant, pick the analytic TL
field by name, plan it with the DP and print J_s (dB re 1 uPa^2 h), the
speed per leg (kn) and the registered TL fields, propagation models and
source-level models.

    .venv/bin/python examples/07_public_api.py
"""

from __future__ import annotations


def main() -> None:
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


if __name__ == "__main__":
    main()
