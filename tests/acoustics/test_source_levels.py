"""Ship source-level models: JOMOPANS-ECHO by hand, AIS mapping, comparison models, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import mute_console.cli.main as cli_main
from mute_console.acoustics.bands import STANDARD_BANDS, decidecade_bands
from mute_console.acoustics.source_levels import (
    JE_CLASS_NAMES,
    JE_CLASSES,
    MODELS,
    Ship,
    get_model,
    je_class_for_ais_type,
    jomopans_echo,
    randi,
    ross,
    wittekind,
)
from mute_console.errors import MuteError

lg = math.log10
FT = 0.3048


def band(nominal_hz: float) -> int:
    """Position of a nominal band in STANDARD_BANDS."""
    return int(np.flatnonzero(STANDARD_BANDS.nominal_hz == nominal_hz)[0])


def exact_centre(n: int) -> float:
    """Exact centre of decidecade band n (Hz), written out: 1000 * 10^(n/10)."""
    return 1000.0 * 10.0 ** (n / 10.0)


# ---------------------------------------------------------------- JOMOPANS-ECHO by hand


def test_je_other_c1_ship_by_hand() -> None:
    """C1 ship: class other (v_c = 7.4 kn, K = 191, D = 3, f1 = 480/7.4 Hz), 12.7 kn, 684.97 ft."""
    spec = get_model("jomopans-echo").spectrum(Ship(ship_class="other", speed_kn=12.7, length_ft=684.97))
    f1 = 480.0 / 7.4
    speed = 60.0 * lg(12.7 / 7.4)
    length = 20.0 * lg(684.97 / 300.0)
    for nominal, f in ((100.0, 100.0), (1000.0, 1000.0), (12.5, exact_centre(-19))):
        expected = 191.0 - 20.0 * lg(f1) - 10.0 * lg((1.0 - f / f1) ** 2 + 3.0**2) + speed + length
        assert spec.density_db[band(nominal)] == pytest.approx(expected, abs=0.01)
    # the same numbers evaluated once by hand with a calculator
    assert spec.density_db[band(100)] == pytest.approx(166.32, abs=0.01)
    assert spec.density_db[band(1000)] == pytest.approx(152.64, abs=0.01)
    assert spec.density_db[band(12.5)] == pytest.approx(166.16, abs=0.01)


def test_je_container_low_frequency_hump_by_hand() -> None:
    """Container (v_c 18 kn): below 100 Hz K_LF = 208, f1_LF = 600/18 Hz, D_LF = 0.8; main term at 100 Hz."""
    ship = Ship(ship_class="container", speed_kn=16.0, length_m=300.0)
    spec = get_model("jomopans-echo").spectrum(ship)
    speed = 60.0 * lg(16.0 / 18.0)
    length = 20.0 * lg(300.0 / FT / 300.0)
    f50 = exact_centre(-13)  # the "50 Hz" band, 50.119 Hz
    f1_lf = 600.0 / 18.0
    low = 208.0 - 40.0 * lg(f1_lf) + 10.0 * lg(f50) - 10.0 * lg((1.0 - (f50 / f1_lf) ** 2) ** 2 + 0.8**2)
    assert spec.density_db[band(50)] == pytest.approx(low + speed + length, abs=0.01)
    assert spec.density_db[band(50)] == pytest.approx(167.85, abs=0.01)
    f1 = 480.0 / 18.0
    main = 191.0 - 20.0 * lg(f1) - 10.0 * lg((1.0 - 100.0 / f1) ** 2 + 3.0**2)
    assert spec.density_db[band(100)] == pytest.approx(main + speed + length, abs=0.01)
    assert spec.density_db[band(100)] == pytest.approx(157.54, abs=0.01)


def test_je_cruise_d4_and_tanker_dlf1_by_hand() -> None:
    cruise = get_model("jomopans-echo").spectrum(Ship(ship_class="cruise", speed_kn=20.0, length_m=250.0))
    f1 = 480.0 / 17.1
    expected = (
        191.0
        - 20.0 * lg(f1)
        - 10.0 * lg((1.0 - 1000.0 / f1) ** 2 + 4.0**2)
        + 60.0 * lg(20.0 / 17.1)
        + 20.0 * lg(250.0 / FT / 300.0)
    )
    assert cruise.density_db[band(1000)] == pytest.approx(expected, abs=0.01)
    assert cruise.density_db[band(1000)] == pytest.approx(144.01, abs=0.01)

    tanker = get_model("jomopans-echo").spectrum(Ship(ship_class="tanker", speed_kn=10.0, length_m=250.0))
    f = exact_centre(-19)
    f1_lf = 600.0 / 12.4
    expected = (
        208.0
        - 40.0 * lg(f1_lf)
        + 10.0 * lg(f)
        - 10.0 * lg((1.0 - (f / f1_lf) ** 2) ** 2 + 1.0**2)
        + 60.0 * lg(10.0 / 12.4)
        + 20.0 * lg(250.0 / FT / 300.0)
    )
    assert tanker.density_db[band(12.5)] == pytest.approx(expected, abs=0.01)
    assert tanker.density_db[band(12.5)] == pytest.approx(152.03, abs=0.01)


def test_je_has_the_13_classes_with_published_reference_speeds() -> None:
    expected = {
        "fishing": 6.4,
        "tug": 3.7,
        "naval": 11.1,
        "recreational": 10.6,
        "government": 8.0,
        "cruise": 17.1,
        "passenger": 9.7,
        "bulker": 13.9,
        "container": 18.0,
        "vehicle_carrier": 15.8,
        "tanker": 12.4,
        "other": 7.4,
        "dredger": 9.5,
    }
    assert set(JE_CLASS_NAMES) == set(expected)
    assert {n: c.reference_speed_kn for n, c in JE_CLASSES.items()} == expected
    assert {n for n, c in JE_CLASSES.items() if c.is_cargo} == {
        "bulker",
        "container",
        "vehicle_carrier",
        "tanker",
    }
    assert {n: c.d_lf for n, c in JE_CLASSES.items() if c.is_cargo} == {
        "bulker": 0.8,
        "container": 0.8,
        "vehicle_carrier": 1.0,
        "tanker": 1.0,
    }
    assert JE_CLASSES["cruise"].d == 4.0
    assert all(c.d == 3.0 for n, c in JE_CLASSES.items() if n != "cruise")


def test_je_class_names_aliases_and_unknown() -> None:
    assert Ship(ship_class="Research", speed_kn=10, length_m=50).ship_class == "government"
    assert Ship(ship_class="vehicle-carrier", speed_kn=10, length_m=50).ship_class == "vehicle_carrier"
    with pytest.raises(MuteError, match=r"ship_class.*unknown ship class 'submarine'"):
        Ship.validated(ship_class="submarine", speed_kn=10, length_m=50)


def test_band_level_is_density_plus_ten_log_bandwidth() -> None:
    spec = get_model("jomopans-echo").spectrum(Ship(ship_class="bulker", speed_kn=13.0, length_m=190.0))
    width_1k = 1000.0 * (10.0**0.05 - 10.0**-0.05)  # 230.77 Hz
    assert spec.band_level_db[band(1000)] == pytest.approx(spec.density_db[band(1000)] + 10.0 * lg(width_1k))
    widths = STANDARD_BANDS.centre_hz * (10.0**0.05 - 10.0**-0.05)
    np.testing.assert_allclose(spec.band_level_db, spec.density_db + 10.0 * np.log10(widths), atol=1e-9)


def test_broadband_is_the_power_sum_of_band_levels() -> None:
    spec = get_model("jomopans-echo").spectrum(Ship(ship_class="other", speed_kn=12.7, length_ft=684.97))
    by_hand = 10.0 * lg(sum(10.0 ** (level / 10.0) for level in spec.band_level_db))
    assert spec.broadband_db == pytest.approx(by_hand, abs=1e-9)
    assert spec.broadband_db == pytest.approx(191.97, abs=0.01)  # C1 ship at 12.7 kn
    assert jomopans_echo.broadband_db("other", 12.7, 684.97 * FT) == pytest.approx(spec.broadband_db)


def test_optional_20khz_bands() -> None:
    bands = decidecade_bands(12.5, 20_000)
    spec = get_model("jomopans-echo").spectrum(
        Ship(ship_class="other", speed_kn=12.7, length_ft=684.97), bands
    )
    assert len(spec.band_level_db) == 33
    f1 = 480.0 / 7.4
    f = exact_centre(13)  # "20 kHz" band
    expected = (
        191.0
        - 20.0 * lg(f1)
        - 10.0 * lg((1.0 - f / f1) ** 2 + 9.0)
        + 60.0 * lg(12.7 / 7.4)
        + 20.0 * lg(684.97 / 300)
    )
    assert spec.density_db[-1] == pytest.approx(expected, abs=0.01)


def test_speed_vectorisation_equals_scalar_loop() -> None:
    speeds = np.array([[6.0, 8.5, 10.0], [12.7, 14.2, 16.0]])
    length = 684.97 * FT
    for cls in ("other", "container", "cruise"):
        grid = jomopans_echo.band_levels_db(cls, speeds, length)
        assert grid.shape == (2, 3, 30)
        for idx in np.ndindex(speeds.shape):
            one = get_model("jomopans-echo").band_levels_db(
                Ship(ship_class=cls, speed_kn=float(speeds[idx]), length_m=length)
            )
            np.testing.assert_allclose(grid[idx], one, atol=1e-10)
        split = (
            jomopans_echo.speed_independent_band_levels_db(cls, length)[np.newaxis, np.newaxis, :]
            + (jomopans_echo.speed_term_db(cls, speeds)[..., np.newaxis])
        )
        np.testing.assert_allclose(split, grid, atol=1e-10)
        model = get_model("jomopans-echo")
        loop = [
            [model.spectrum(Ship(ship_class=cls, speed_kn=v, length_m=length)).broadband_db for v in row]
            for row in speeds
        ]
        np.testing.assert_allclose(jomopans_echo.broadband_db(cls, speeds, length), loop, atol=1e-10)


def test_speed_term_is_sixty_log_and_rejects_bad_speed() -> None:
    assert jomopans_echo.speed_term_db("other", 7.4 * 2) == pytest.approx(60.0 * lg(2.0))
    with pytest.raises(MuteError, match="speed_kn"):
        jomopans_echo.speed_term_db("other", [10.0, -1.0])


# ---------------------------------------------------------------- AIS type -> class


# The MUTE-DSS appendix table, written out here independently of the code under test.
_OTHER_IDS = sorted(set(range(100)) - {30, 31, 32, 52, 35, 36, 37, 51, 53, 55, 33, *range(60, 90)})


def test_ais_row_fishing_is_30() -> None:
    assert je_class_for_ais_type(30) == "fishing"


@pytest.mark.parametrize("ais_type", [31, 32, 52])
def test_ais_row_tug_is_31_32_52(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "tug"


def test_ais_row_naval_is_35() -> None:
    assert je_class_for_ais_type(35) == "naval"


@pytest.mark.parametrize("ais_type", [36, 37])
def test_ais_row_recreational_is_36_37(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "recreational"


@pytest.mark.parametrize("ais_type", [51, 53, 55])
def test_ais_row_government_research_is_51_53_55(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "government"


@pytest.mark.parametrize("ais_type", range(60, 70))
def test_ais_row_cruise_is_60_69_longer_than_100_m(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type, length_m=100.5) == "cruise"
    assert je_class_for_ais_type(ais_type, length_m=290.0) == "cruise"


@pytest.mark.parametrize("ais_type", range(60, 70))
def test_ais_row_passenger_is_60_69_up_to_100_m(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type, length_m=100.0) == "passenger"
    assert je_class_for_ais_type(ais_type, length_m=40.0) == "passenger"
    with pytest.raises(MuteError, match="length"):
        je_class_for_ais_type(ais_type)


@pytest.mark.parametrize("ais_type", [70, 75, 76, 77, 78, 79])
def test_ais_row_bulker_is_70_75_79_at_service_speed_up_to_16_kn(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type, speed_kn=16.0) == "bulker"
    assert je_class_for_ais_type(ais_type, speed_kn=12.7) == "bulker"
    with pytest.raises(MuteError, match="speed"):
        je_class_for_ais_type(ais_type)


@pytest.mark.parametrize("ais_type", [71, 72, 73, 74])
def test_ais_row_container_is_71_74_at_any_speed(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "container"
    for speed in (8.0, 16.0, 16.1, 24.0):
        assert je_class_for_ais_type(ais_type, speed_kn=speed) == "container"


@pytest.mark.parametrize("ais_type", [70, 75, 76, 77, 78, 79])
def test_ais_row_container_is_70_75_79_above_16_kn(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type, speed_kn=16.1) == "container"
    assert je_class_for_ais_type(ais_type, speed_kn=21.0) == "container"


def test_ais_row_vehicle_carrier_has_no_ais_id() -> None:
    classes = {
        je_class_for_ais_type(t, length_m=length, speed_kn=speed)
        for t in range(100)
        for length in (50.0, 200.0)
        for speed in (12.0, 20.0)
    }
    assert "vehicle_carrier" not in classes


@pytest.mark.parametrize("ais_type", range(80, 90))
def test_ais_row_tanker_is_80_89(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "tanker"


def test_ais_row_dredger_is_33() -> None:
    assert je_class_for_ais_type(33) == "dredger"


@pytest.mark.parametrize("ais_type", _OTHER_IDS)
def test_ais_row_other_is_every_other_id(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "other"


@pytest.mark.parametrize("ais_type", [50, 54, 58, 59])
def test_ais_pilot_law_enforcement_medical_are_other_not_government(ais_type: int) -> None:
    assert je_class_for_ais_type(ais_type) == "other"


def test_every_ais_type_0_to_99_maps_to_a_je_class() -> None:
    for t in range(100):
        assert je_class_for_ais_type(t, length_m=200.0, speed_kn=14.0) in JE_CLASS_NAMES


@pytest.mark.parametrize("bad", [100, -1, 255, "x7", 70.5])
def test_unknown_ais_type_names_the_id(bad: object) -> None:
    with pytest.raises(MuteError, match=f"unknown AIS ship type {bad!r}"):
        je_class_for_ais_type(bad, length_m=200.0, speed_kn=12.0)  # type: ignore[arg-type]


# ---------------------------------------------------------------- comparison models


def test_randi_by_hand() -> None:
    """RANDI 3.1 at 100 Hz (f < 500, length correction) and 1000 Hz (173.2 - 18 log f), 14 kn, 600 ft."""
    ship = Ship(ship_class="bulker", speed_kn=14.0, length_ft=600.0)
    spec = get_model("randi").spectrum(ship)
    common = 60.0 * lg(14.0 / 12.0) + 20.0 * lg(600.0 / 300.0) + 3.0
    dl = 600.0**1.15 / 3643.0
    l0_100 = -10.0 * lg(10.0 ** (-1.06 * 2.0 - 14.34) + 10.0 ** (3.32 * 2.0 - 21.425))
    df_100 = 22.3 - 9.77 * 2.0
    assert spec.density_db[band(100)] == pytest.approx(l0_100 + common + df_100 * dl, abs=0.01)
    assert spec.density_db[band(1000)] == pytest.approx(173.2 - 18.0 * 3.0 + common, abs=0.01)
    f = exact_centre(-19)
    l0 = -10.0 * lg(10.0 ** (-1.06 * lg(f) - 14.34) + 10.0 ** (3.32 * lg(f) - 21.425))
    assert spec.density_db[band(12.5)] == pytest.approx(l0 + common + 8.1 * dl, abs=0.01)


def test_ross_by_hand() -> None:
    """Ross: L(>100 Hz) = 112 + 50 log(U/10) + 15 log(DT); density L + 20 - 20 log f above 100 Hz."""
    ship = Ship(ship_class="bulker", speed_kn=13.0, length_m=200.0, displacement_t=50_000.0)
    spec = get_model("ross").spectrum(ship)
    total = 112.0 + 50.0 * lg(13.0 / 10.0) + 15.0 * lg(50_000.0)
    assert spec.density_db[band(1000)] == pytest.approx(total + 20.0 - 60.0, abs=0.01)
    assert spec.density_db[band(100)] == pytest.approx(total + 20.0 - 40.0, abs=0.01)
    assert spec.density_db[band(20)] == pytest.approx(total + 20.0 - 40.0, abs=0.01)  # held flat below 100 Hz
    # the A/f^2 density integrates back to L(>100 Hz): 10 log10(A / 100 Hz)
    assert 10.0 * lg(10.0 ** ((total + 20.0) / 10.0) / 100.0) == pytest.approx(total)
    assert ross.level_above_100hz_db(13.0, 50_000.0) == pytest.approx(total)


def test_wittekind_by_hand() -> None:
    """Wittekind components at the 50 Hz band; levels are decidecade band levels."""
    ship = Ship(
        ship_class="bulker",
        speed_kn=14.0,
        length_m=200.0,
        displacement_t=30_000.0,
        block_coefficient=0.8,
        cavitation_inception_speed_kn=9.0,
        engine_mass_t=50.0,
        engine_count=2,
        engine_mounting="rigid",
    )
    spec = get_model("wittekind").spectrum(ship)
    f = exact_centre(-13)
    size = (20.0 / 3.0) * lg(30_000.0 / 10_000.0)
    poly = 125.0 + 0.35 * f - 8e-3 * f**2 + 6e-5 * f**3 - 2e-7 * f**4 + 2.2e-10 * f**5
    f1 = poly + 80.0 * lg(4.0 * 0.8 * 14.0 / 9.0) + size
    f2 = -5.0 * math.log2(f) - 1000.0 / f + 10.0 + size + 60.0 * lg(1000.0 * 0.8 * 14.0 / 9.0)
    f3 = 1e-7 * f**2 - 0.01 * f + 140.0 + 15.0 * lg(50.0) + 10.0 * lg(2.0) + 15.0
    expected = 10.0 * lg(10.0 ** (f1 / 10.0) + 10.0 ** (f2 / 10.0) + 10.0 ** (f3 / 10.0))
    assert spec.band_level_db[band(50)] == pytest.approx(expected, abs=0.01)
    # above the polynomial's minimum (~410 Hz) F1 is dropped: only F2 and F3
    f = 1000.0
    f2 = -5.0 * math.log2(f) - 1000.0 / f + 10.0 + size + 60.0 * lg(1000.0 * 0.8 * 14.0 / 9.0)
    f3 = 1e-7 * f**2 - 0.01 * f + 140.0 + 15.0 * lg(50.0) + 10.0 * lg(2.0) + 15.0
    expected = 10.0 * lg(10.0 ** (f2 / 10.0) + 10.0 ** (f3 / 10.0))
    assert spec.band_level_db[band(1000)] == pytest.approx(expected, abs=0.01)
    assert 400.0 < wittekind.F1_UPPER_HZ < 420.0


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("speed_kn", [12.0, 13.5, 15.0])
def test_models_give_plausible_broadband_for_a_200_m_cargo_ship(name: str, speed_kn: float) -> None:
    ship = Ship(ship_class="bulker", speed_kn=speed_kn, length_m=200.0)
    spec = get_model(name).spectrum(ship)
    assert np.all(np.isfinite(spec.band_level_db))
    assert np.all(np.isfinite(spec.density_db))
    assert 140.0 <= spec.broadband_db <= 200.0


@pytest.mark.parametrize("name", list(MODELS))
def test_models_respond_to_speed(name: str) -> None:
    """JE, Ross, RANDI scale every band with speed; Wittekind's engine term does not, so >= per band."""
    model = get_model(name)
    base = Ship(ship_class="bulker", speed_kn=8.0, length_m=200.0)
    speeds = [8.0, 10.0, 12.0, 14.0, 16.0]
    levels = np.array([model.band_levels_db(base.with_speed(v)) for v in speeds])
    broadband = [model.spectrum(base.with_speed(v)).broadband_db for v in speeds]
    assert np.all(np.diff(broadband) > 0)
    if name == "wittekind":
        assert np.all(np.diff(levels, axis=0) >= -1e-9)
    else:
        assert np.all(np.diff(levels, axis=0) > 0)


def test_randi_and_ross_density_broadcast_over_speed() -> None:
    f = STANDARD_BANDS.centre_hz
    grid = randi.density_db(np.array([10.0, 12.0]), 600.0, f)
    assert grid.shape == (2, 30)
    np.testing.assert_allclose(grid[1], randi.density_db(12.0, 600.0, f))
    assert ross.density_db(np.array([10.0, 12.0, 14.0]), 40_000.0, f).shape == (3, 30)


def test_comparison_models_report_assumed_inputs() -> None:
    ship = Ship(ship_class="other", speed_kn=12.7, length_ft=684.97, displacement_t=35_000.0)
    assert get_model("jomopans-echo").spectrum(ship).assumed_inputs == {}
    assert get_model("ross").spectrum(ship).assumed_inputs == {}
    assumed = get_model("wittekind").spectrum(ship).assumed_inputs
    assert "displacement_t" not in assumed
    assert set(assumed) == {
        "block_coefficient",
        "cavitation_inception_speed_kn",
        "engine_mass_t",
        "engine_count",
        "engine_mounting",
    }


def test_ship_units_and_validation() -> None:
    ship = Ship(ship_class="other", speed_kn=12.7, length_ft=684.97)
    assert ship.length_m == pytest.approx(684.97 * 0.3048)
    assert ship.length_ft == pytest.approx(684.97)
    with pytest.raises(MuteError, match="invalid speed_kn"):
        Ship.validated(ship_class="other", speed_kn=-1.0, length_m=100.0)
    with pytest.raises(MuteError, match="invalid length_ft"):
        Ship.validated(ship_class="other", speed_kn=10.0, length_ft=0.0)
    with pytest.raises(MuteError, match="invalid block_coefficient"):
        Ship.validated(ship_class="other", speed_kn=10.0, length_m=100.0, block_coefficient=1.5)
    with pytest.raises(MuteError, match="unknown source-level model"):
        get_model("nope")


# ---------------------------------------------------------------- CLI


@pytest.fixture
def run(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):  # type: ignore[no-untyped-def]
    """Call ``mute source-level ...`` through cli.main.main; returns (exit code, stdout, stderr)."""
    # only this command is under test; other command modules may be work in progress
    monkeypatch.setattr(cli_main, "COMMAND_MODULES", ("mute_console.cli.source_level_cmd",))

    def _run(*argv: str) -> tuple[int, str, str]:
        code = cli_main.main(["source-level", *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return _run


C1 = ("--ship-class", "other", "--speed-kn", "12.7", "--length-ft", "684.97")


def test_cli_json_shape(run) -> None:  # type: ignore[no-untyped-def]
    code, out, _ = run("--model", "jomopans-echo", *C1, "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("model", "bands_hz", "band_level_db", "density_db", "broadband_db", "ship_class"):
        assert key in data
    assert data["model"] == "jomopans-echo"
    assert data["ship_class"] == "other"
    assert len(data["bands_hz"]) == len(data["band_level_db"]) == len(data["density_db"]) == 30
    assert data["bands_hz"][0] == 12.5 and data["bands_hz"][-1] == 10_000
    assert data["broadband_db"] == pytest.approx(191.97, abs=0.01)


def test_cli_ais_type_and_f_max(run) -> None:  # type: ignore[no-untyped-def]
    code, out, _ = run(
        "--ais-type", "70", "--speed-kn", "12.7", "--length-m", "200", "--f-max", "20000", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert data["ship_class"] == "bulker" and data["ais_type"] == 70
    assert len(data["bands_hz"]) == 33


def test_cli_compare_draws_figure(run, tmp_path) -> None:  # type: ignore[no-untyped-def]
    png = tmp_path / "cmp.png"
    code, out, _ = run(*C1, "--compare", "--out", str(png), "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data["models"]) == set(MODELS)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, _ = run(*C1, "--compare")
    assert code == 0 and "broadband" in out


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (("--ship-class", "submarine", "--speed-kn", "10", "--length-m", "100"), "--ship-class"),
        (("--ship-class", "other", "--speed-kn", "-3", "--length-m", "100"), "--speed-kn"),
        (
            ("--ship-class", "other", "--ais-type", "70", "--speed-kn", "10", "--length-m", "100"),
            "--ais-type",
        ),
        (("--speed-kn", "10", "--length-m", "100"), "--ais-type"),
        (("--ais-type", "123", "--speed-kn", "10", "--length-m", "100"), "--ais-type"),
        (("--ship-class", "other", "--speed-kn", "10"), "--length-ft"),
        (("--model", "nope", *C1), "--model"),
        ((*C1, "--f-max", "50000"), "--f-max"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(run, argv: tuple[str, ...], field: str) -> None:  # type: ignore[no-untyped-def]
    code, out, err = run(*argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert field in err


def test_cli_help_is_meaningful(run, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    code, text, _ = run("--help")
    assert code == 0
    for needle in ("--ship-class", "--ais-type", "--compare", "dB re 1 uPa m", "jomopans-echo", "wittekind"):
        assert needle in text


# ---------------------------------------------------------------- speed-separable form


@pytest.mark.parametrize("ship_class", JE_CLASS_NAMES)
def test_je_separable_levels_are_the_je_functions_bit_for_bit(ship_class: str) -> None:
    from mute_console.acoustics.source_levels import ship_source_levels

    speeds = np.linspace(3.0, 25.0, 45)
    levels = ship_source_levels(ship_class, 187.3)
    assert levels.model == "jomopans-echo" and levels.speed_exponent == 6
    assert levels.reference_speed_kn == JE_CLASSES[ship_class].reference_speed_kn
    np.testing.assert_array_equal(
        levels.band_levels_db(speeds), jomopans_echo.band_levels_db(ship_class, speeds, 187.3)
    )
    np.testing.assert_array_equal(
        levels.band_levels_db(12.7), jomopans_echo.band_levels_db(ship_class, 12.7, 187.3)
    )
    np.testing.assert_array_equal(
        levels.broadband_db(speeds), jomopans_echo.broadband_db(ship_class, speeds, 187.3)
    )


@pytest.mark.parametrize("name", ["jomopans-echo", "ross"])
def test_separable_levels_match_the_models_own_spectrum(name: str) -> None:
    from mute_console.acoustics.source_levels import source_levels_of

    ship = Ship(ship_class="bulker", speed_kn=9.0, length_m=200.0, displacement_t=30_000.0)
    levels = source_levels_of(ship, STANDARD_BANDS, name)
    model = get_model(name)
    for v in (6.0, 10.0, 14.5):
        np.testing.assert_allclose(
            levels.band_levels_db(v), model.band_levels_db(ship.with_speed(v)), atol=1e-9
        )
    assert levels.reference_band_db.flags.writeable is False


def test_only_separable_models_can_be_planned_with() -> None:
    from mute_console.acoustics.source_levels import separable_models, ship_source_levels

    assert separable_models() == ("jomopans-echo", "ross")
    with pytest.raises(MuteError, match=r"'wittekind' has no speed-separable form.*jomopans-echo, ross"):
        ship_source_levels("other", 200.0, model="wittekind")
    with pytest.raises(MuteError, match="unknown ship class 'submarine'"):
        ship_source_levels("submarine", 200.0)
    with pytest.raises(MuteError, match="speed_kn must be > 0"):
        ship_source_levels("other", 200.0).band_levels_db([10.0, 0.0])
