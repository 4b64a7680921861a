"""The ECHO seasonal slowdown on the synthetic baseline: season, targets, zones, participation, outputs."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

import numpy as np
import pytest
import yaml

from mute_console.data.environment import Environment, load_environment
from mute_console.errors import MuteError
from mute_console.io.ais import read_ais
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.baseline import ECHO_LABEL, SYNTHETIC_LABEL, baseline_voyage, scenario_track_xy
from mute_console.planning.echo_slowdown import (
    DEFAULT_ZONES,
    PUBLISHED_SEASONS,
    EchoSlowdown,
    decide,
    zone_intervals_nm,
)
from mute_console.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from mute_console.voyage import Voyage

JULY_2023 = datetime(2023, 7, 15, 8, 0, tzinfo=UTC)


@pytest.fixture(scope="module")
def env() -> Environment:
    return load_environment()


def _with(scenario: Scenario, voyage: dict[str, Any] | None = None, **echo: Any) -> Scenario:
    """``scenario`` with ``baseline.echo_slowdown`` fields (and ``voyage`` fields) replaced, re-validated."""
    data = scenario.model_dump(mode="json")
    data["baseline"]["echo_slowdown"] = {**data["baseline"]["echo_slowdown"], **echo}
    data["voyage"].update(voyage or {})
    return parse_scenario(data, path=scenario.path)


def _along_nm(v: Voyage) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(v.speeds_kn * v.leg_duration_s / 3600.0)])


# ------------------------------------------------------------------------- decisions
def test_auto_applies_in_season_and_names_why() -> None:
    d = decide(EchoSlowdown(), "other", JULY_2023)
    assert d.applied and d.year == 2023 and d.target_kn == 11.0
    assert "2023-07-15 is in the 2023 season" in d.reason
    assert [z.name for z in d.zones] == ["Haro Strait", "Boundary Pass"]
    assert decide(EchoSlowdown(), "container", JULY_2023).target_kn == 14.5


def test_auto_outside_season_without_date_or_published_year_is_off_with_reason() -> None:
    late = decide(EchoSlowdown(), "other", datetime(2023, 12, 2, tzinfo=UTC))
    assert not late.applied and "outside the 2023 season (06-01 to 11-30)" in late.reason
    no_date = decide(EchoSlowdown(), "other", None)
    assert not no_date.applied and "voyage.departure_utc not given" in no_date.reason
    unknown = decide(EchoSlowdown(), "other", datetime(2019, 8, 1, tzinfo=UTC))
    assert not unknown.applied and "no published 2019 targets" in unknown.reason


def test_published_seasons_by_year() -> None:
    assert set(PUBLISHED_SEASONS) == {2017, 2018, 2020, 2021, 2023, 2025}
    trial = decide(EchoSlowdown(), "container", datetime(2017, 9, 1, tzinfo=UTC))
    assert trial.target_kn == 11.0 and [z.name for z in trial.zones] == ["Haro Strait"]
    assert not decide(EchoSlowdown(), "bulker", datetime(2017, 10, 7, tzinfo=UTC)).applied
    assert decide(EchoSlowdown(), "bulker", datetime(2018, 8, 1, tzinfo=UTC)).target_kn == 12.5
    assert decide(EchoSlowdown(), "tanker", datetime(2020, 7, 1, tzinfo=UTC)).target_kn == 11.5
    assert not decide(EchoSlowdown(), "tanker", datetime(2020, 6, 30, tzinfo=UTC)).applied
    assert decide(EchoSlowdown(), "cruise", datetime(2025, 11, 30, tzinfo=UTC)).target_kn == 14.5


def test_modes_classes_and_overrides() -> None:
    assert decide(EchoSlowdown(mode="on"), "other", None).applied  # default year 2023
    assert not decide(EchoSlowdown(mode="off"), "other", JULY_2023).applied
    fishing = decide(EchoSlowdown(mode="on"), "fishing", None)
    assert not fishing.applied and "no target for class 'fishing'" in fishing.reason
    ais = decide(EchoSlowdown(mode="on"), "other", None, synthetic=False)
    assert not ais.applied and "AIS baseline" in ais.reason
    custom = EchoSlowdown(season=("05-01", "05-31"), target_speeds_kn={"other": 9.5})
    d = decide(custom, "other", datetime(2019, 5, 20, tzinfo=UTC))
    assert d.applied and d.target_kn == 9.5 and d.source == "scenario"


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="not a MM-DD date"):
        EchoSlowdown(season=("06-31", "07-01"))
    with pytest.raises(ValueError, match="after its end"):
        EchoSlowdown(season=("09-01", "06-01"))
    with pytest.raises(ValueError, match="unknown ship class 'freighter'"):
        EchoSlowdown(target_speeds_kn={"freighter": 11.0})
    with pytest.raises(ValueError, match="participation"):
        EchoSlowdown(participation=1.5)
    with pytest.raises(ValueError, match="edges cross"):
        EchoSlowdown(zones=[{"name": "bow tie", "polygon": [[48, -123], [49, -122], [48, -122], [49, -123]]}])
    assert EchoSlowdown(mode=True).mode == "on"  # YAML 1.1 reads a bare `on` as true


def test_scenario_fields_name_bad_values() -> None:
    data = yaml.safe_load((SCENARIOS_DIR / "C1M1.yaml").read_text())
    data["voyage"]["departure_utc"] = "2023-07-15T08:00:00"  # no offset
    data["baseline"]["echo_slowdown"]["mode"] = "sometimes"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    text = "\n".join(info.value.problems)
    assert "voyage.departure_utc" in text and "baseline.echo_slowdown.mode" in text


# ----------------------------------------------------------------------------- zones
def test_zones_cover_haro_strait_and_boundary_pass_on_the_lane(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1.yaml")
    stretches = zone_intervals_nm(scenario_track_xy(scenario, env), DEFAULT_ZONES)
    names = [s[0] for s in stretches]
    assert names == ["Boundary Pass", "Haro Strait"]  # outbound: Boundary Pass first
    lengths = {name: b - a for name, a, b in stretches}
    # Joy et al. (2019): the 2017 trial zone was 16 NM of Haro Strait lanes (Discovery to Henry Island)
    assert 14.0 < lengths["Haro Strait"] < 22.0
    assert 6.0 < lengths["Boundary Pass"] < 18.0
    assert stretches[0][2] == pytest.approx(stretches[1][1], abs=0.01)  # the zones meet at Turn Point


# -------------------------------------------------------------------------- baseline
@pytest.mark.parametrize("case", ["C1M1", "C2M2"])
def test_paper_cases_sail_the_slowdown_and_keep_tdt_eta(env: Environment, case: str) -> None:
    scenario = load_scenario(SCENARIOS_DIR / f"{case}.yaml")
    assert scenario.baseline.echo_slowdown.mode == "on"
    v = baseline_voyage(scenario, env)
    off = baseline_voyage(_with(scenario, mode="off"), env)
    assert v.label == ECHO_LABEL and off.label == SYNTHETIC_LABEL
    assert "11 kn for class other" in v.notes["echo_slowdown"] and "off" in off.notes["echo_slowdown"]
    for voyage in (v, off):
        assert voyage.eta_h == pytest.approx(scenario.voyage.eta_h)
        assert voyage.tdt_nm == pytest.approx(scenario.baseline.tdt_nm, abs=1e-4)
    stretches = zone_intervals_nm(scenario_track_xy(scenario, env), DEFAULT_ZONES)
    start, end = stretches[0][1], stretches[-1][2]
    along = _along_nm(v)[:-1]
    inside = (along >= start) & (along <= end)
    assert inside.sum() >= 10 and np.all(v.speeds_kn[inside] <= 11.0 + 1e-9)
    # the time lost in the zones is made up by cruising faster elsewhere
    assert float(v.notes["cruise_kn"]) > float(off.notes["cruise_kn"]) + 0.3
    assert float(v.notes["cruise_kn_without_echo"]) == pytest.approx(float(off.notes["cruise_kn"]))


def test_participation_sets_the_fleet_mean_zone_speed(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1.yaml")
    free = float(baseline_voyage(_with(scenario, mode="off"), env).notes["cruise_kn"])
    half = baseline_voyage(_with(scenario, participation=0.5), env)
    assert float(half.notes["echo_zone_speed_kn"]) == pytest.approx(0.5 * 11.0 + 0.5 * free, abs=1e-3)
    assert float(half.notes["cruise_kn"]) > free  # the lost time is made up elsewhere
    none = baseline_voyage(_with(scenario, participation=0.0), env)
    off = baseline_voyage(_with(scenario, mode="off"), env)
    assert none.label == SYNTHETIC_LABEL and "participation is 0" in none.notes["echo_slowdown"]
    np.testing.assert_allclose(none.speeds_kn, off.speeds_kn, atol=1e-9)


def test_auto_follows_the_departure_date(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M2.yaml")
    summer = baseline_voyage(_with(scenario, {"departure_utc": "2023-08-01T06:00:00Z"}, mode="auto"), env)
    winter = baseline_voyage(_with(scenario, {"departure_utc": "2023-01-10T06:00:00Z"}, mode="auto"), env)
    assert summer.label == ECHO_LABEL and "2023-08-01 is in the 2023 season" in summer.notes["echo_slowdown"]
    assert winter.label == SYNTHETIC_LABEL and "outside the 2023 season" in winter.notes["echo_slowdown"]


def test_an_eta_the_slowdown_cannot_keep_names_the_slowdown(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C2M2.yaml")
    data = scenario.model_dump(mode="json")
    data["voyage"]["eta_h"] = 8.8  # 14.09 kn mean: feasible at 14.5 kn without the slowdown
    tight = parse_scenario(data, path=scenario.path)
    baseline_voyage(_with(tight, mode="off"), env)
    with pytest.raises(MuteError, match=r"ECHO slowdown.*echo_slowdown\.mode: off"):
        baseline_voyage(tight, env)


def test_ais_baselines_say_the_slowdown_is_not_applied(env: Environment) -> None:
    v = baseline_voyage(load_scenario(SCENARIOS_DIR / "C1M1-ais-sample.yaml"), env, read_ais)
    assert "AIS baseline is the voyage the ship sailed" in v.notes["echo_slowdown"]
