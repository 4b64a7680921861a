"""Checks of a scenario against the real environment (positions on land, too shallow, off the grid).

:func:`check_runnable` runs every check ``mute run`` makes before it computes
anything (positions, the AIS file, the baseline voyage, the whales'
placement), so ``mute scenario check`` says "valid" only to scenarios that run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mute_console.data.environment import Environment, load_environment
from mute_console.errors import MuteError
from mute_console.scenario import Scenario, ScenarioError

if TYPE_CHECKING:
    from mute_console.planning.ais import AisReader


def format_position(lat: float, lon: float) -> str:
    """``48.53000 N 123.08000 W``: degrees with hemisphere letters (never a negative E)."""
    ns = "N" if lat >= 0 else "S"
    ew = "E" if lon >= 0 else "W"
    return f"{abs(lat):.5f} {ns} {abs(lon):.5f} {ew}"


def environment_problems(scenario: Scenario, env: Environment) -> list[str]:
    """One line per position in the scenario that the environment rejects."""
    problems: list[str] = []
    ship = scenario.ship
    need = ship.draft_m + ship.under_keel_clearance_m
    for field in ("departure", "destination"):
        point = getattr(scenario.voyage, field)
        depth = float(env.depth_ll(point.lat, point.lon))
        where = f"voyage.{field}: {format_position(point.lat, point.lon)}"
        if not np.isfinite(depth):
            problems.append(f"{where} is outside the bathymetry grid")
        elif not bool(env.is_water_ll(point.lat, point.lon)):
            problems.append(f"{where} is on land")
        elif depth < need:
            problems.append(
                f"{where} is {depth:.1f} m deep, less than draft + under-keel clearance {need:.1f} m"
            )
    for i, whale in enumerate(scenario.whales.fixed):
        where = f"whales.fixed.{i}: {format_position(whale.lat, whale.lon)}"
        depth = float(env.depth_ll(whale.lat, whale.lon))
        if not np.isfinite(depth):
            problems.append(f"{where} is outside the bathymetry grid")
        elif not bool(env.is_water_ll(whale.lat, whale.lon)):
            problems.append(f"{where} is on land")
        elif whale.depth_m > depth:
            problems.append(f"{where}: depth_m {whale.depth_m} m is below the seabed ({depth:.1f} m)")
    try:
        env.ssp_named(scenario.environment.ssp)
    except Exception as exc:
        problems.append(f"environment.ssp: {exc}")
    base = scenario.baseline
    if base.kind == "ais" and base.ais_file:
        path = scenario.resolve(base.ais_file)
        if not path.exists():
            problems.append(f"baseline.ais_file: {base.ais_file} not found (looked at {path})")
        elif not path.is_file():
            problems.append(f"baseline.ais_file: {base.ais_file} is not a regular file")
    return problems


def check_runnable(
    scenario: Scenario, env: Environment | None = None, read_ais: AisReader | None = None
) -> None:
    """Every check ``mute run`` makes: the environment, then the baseline voyage and the whales.

    ``read_ais`` reads the AIS file of a baseline of kind ``ais``. Raises
    :class:`ScenarioError` with one entry per problem found.
    """
    from mute_console.planning.baseline import baseline_voyage
    from mute_console.planning.exposure import sample_voyage
    from mute_console.whales import whales_for_scenario

    env = env or load_environment()
    check_against_environment(scenario, env)
    source = scenario.path.name if scenario.path else scenario.name
    try:
        voyage = baseline_voyage(scenario, env, read_ais)
        samples = sample_voyage(voyage, 1)
        whales_for_scenario(scenario, env, samples.times_s)
    except ScenarioError:
        raise
    except MuteError as exc:
        raise ScenarioError(source, [str(exc)]) from None


def check_against_environment(scenario: Scenario, env: Environment | None = None) -> None:
    """Raise :class:`ScenarioError` listing every position the real environment rejects."""
    problems = environment_problems(scenario, env or load_environment())
    if problems:
        source = scenario.path.name if scenario.path else scenario.name
        raise ScenarioError(source, problems)
