"""AIS baseline: CSV/NMEA import of the shipped sample, cleaning, resampling, errors, scenario."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import yaml

from mute_console.data.environment import Environment, load_environment
from mute_console.data.geo import KNOT_M_S, lonlat_to_utm
from mute_console.errors import MuteError
from mute_console.io.ais import load_ais_baseline, parse_time, read_ais
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.ais import AisFixes, clean_track, find_gaps, resample_track
from mute_console.planning.baseline import baseline_voyage
from mute_console.scenario import load_scenario, parse_scenario

AIS_DIR = SCENARIOS_DIR / "ais"
CSV = AIS_DIR / "sample_outbound.csv"
NMEA = AIS_DIR / "sample_outbound.nmea"
T0 = 1721052000  # 2024-07-15T14:00:00Z


@pytest.fixture(scope="module")
def env() -> Environment:
    return load_environment()


@pytest.fixture(scope="module")
def make_sample() -> ModuleType:
    """The generator script, imported from its file (it is not a package module)."""
    path = AIS_DIR / "make_sample.py"
    spec = importlib.util.spec_from_file_location("ais_make_sample", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def sample(make_sample: ModuleType, env: Environment) -> object:
    return make_sample.build_sample(env)


def _nmea_sentence(body: str) -> str:
    """``!body*hh`` with the NMEA checksum (XOR of the characters between ``!`` and ``*``)."""
    check = 0
    for ch in body:
        check ^= ord(ch)
    return f"!{body}*{check:02X}"


def _encode(msg: dict, channel: str = "A") -> list[str]:
    from pyais import encode_dict

    return encode_dict(msg, talker_id="AI", sentence_type="VDM", radio_channel=channel)


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# ------------------------------------------------------------------ shipped sample
def test_shipped_sample_is_reproducible(make_sample: ModuleType, sample: object) -> None:
    assert CSV.read_text() == make_sample.csv_text(sample)
    assert NMEA.read_text() == make_sample.nmea_text(sample)
    for path in (CSV, NMEA):
        assert "SYNTHETIC" in path.read_text().splitlines()[0]


def test_csv_and_nmea_give_the_same_cleaned_track(env: Environment) -> None:
    csv = load_ais_baseline(CSV, 24, env=env)
    nmea = load_ais_baseline(NMEA, 24, env=env)
    assert (csv.read.format, nmea.read.format) == ("csv", "nmea")
    assert len(csv.read.fixes) == len(nmea.read.fixes) == 180
    a, b = csv.track, nmea.track
    assert len(a) == len(b) == 174
    np.testing.assert_array_equal(a.time_s, b.time_s)
    gap_m = np.linalg.norm(a.xy_m - b.xy_m, axis=1)
    assert gap_m.max() < 1.0  # CSV prints the AIS-resolution coordinates to 1e-6 deg
    np.testing.assert_allclose(a.sog_kn, b.sog_kn, atol=1e-9)
    np.testing.assert_allclose(a.cog_deg, b.cog_deg, atol=1e-9)
    assert csv.cleaning.dropped == nmea.cleaning.dropped
    np.testing.assert_allclose(csv.voyage.xy_m, nmea.voyage.xy_m, atol=1.0)
    # NMEA extras: the 2-fragment type 5 messages were reassembled and decoded.
    assert nmea.read.message_types[5] == 2
    assert nmea.read.message_types[1] + nmea.read.message_types[3] == 180
    assert nmea.read.vessel_names == {123456789: "SYNTHETIC SAMPLE"}
    assert nmea.read.skipped == {} and csv.read.skipped == {}


@pytest.mark.parametrize("path", [CSV, NMEA], ids=["csv", "nmea"])
def test_cleaning_drops_exactly_the_injected_fixes(path: Path, env: Environment, sample: object) -> None:
    read = read_ais(path)
    cleaning = clean_track(read.fixes, env)
    dropped = sorted((int(t), str(r)) for t, r in zip(read.fixes.time_s, cleaning.reasons, strict=True) if r)
    assert dropped == sample.injected
    assert cleaning.dropped == {
        "no_time": 0, "not_available": 1, "out_of_range": 0, "duplicate": 3, "on_land": 1, "speed_outlier": 1,
    }  # fmt: skip
    good = sample.good
    np.testing.assert_array_equal(cleaning.track.time_s, [sample.start_unix + r.t_s for r in good])
    np.testing.assert_allclose(cleaning.track.lat_deg, [r.lat for r in good], atol=1e-9)
    assert np.all(np.diff(cleaning.track.time_s) > 0)  # sorted although the file is not
    assert not np.all(np.diff(read.fixes.time_s) > 0)


def test_without_environment_the_land_fix_is_a_speed_outlier() -> None:
    cleaning = clean_track(read_ais(CSV).fixes, env=None)
    assert not cleaning.land_checked
    assert cleaning.dropped["on_land"] == 0 and cleaning.dropped["speed_outlier"] == 2
    assert len(cleaning.track) == 174


@pytest.mark.parametrize("n_legs", [24, 100])
def test_resampled_voyage_matches_the_track(n_legs: int, env: Environment) -> None:
    result = load_ais_baseline(CSV, n_legs, env=env)
    v = result.voyage
    track = result.track
    assert (v.label, v.synthetic, v.n_legs) == ("baseline (AIS)", False, n_legs)
    assert v.eta_h == pytest.approx(track.duration_s / 3600.0) and v.eta_h == pytest.approx(2.0)
    assert result.eta_h == v.eta_h
    assert v.tdt_nm == pytest.approx(track.length_nm, rel=0.01)
    assert v.tdt_nm <= track.length_nm + 1e-9  # chords of the cleaned polyline
    assert result.track_length_nm == pytest.approx(track.length_nm)
    # Leg speed = leg length / leg duration.
    leg_m = np.linalg.norm(np.diff(v.xy_m, axis=0), axis=1)
    np.testing.assert_allclose(v.speeds_kn, leg_m / v.leg_duration_s / KNOT_M_S)
    np.testing.assert_allclose(v.leg_duration_s, 7200.0 / n_legs)
    # The voyage starts and ends on the first and last cleaned fix.
    np.testing.assert_allclose(v.xy_m[[0, -1]], track.xy_m[[0, -1]], atol=1e-6)
    np.testing.assert_allclose(result.route_xy_m, track.xy_m, atol=1e-6)
    mid_t, speeds = result.speed_profile
    assert mid_t.shape == speeds.shape == (n_legs,) and 10.0 < float(np.mean(speeds)) < 13.0
    # The 20-min reception gap is bridged and reported.
    assert len(result.gaps) == 1
    gap = result.gaps[0]
    assert (gap.start_s, gap.duration_s) == (3000.0, 1200.0)
    assert 10.0 < gap.implied_speed_kn < 13.0
    assert "20.0 min" in v.notes["gaps"]
    assert result.summary()["dropped"] == result.cleaning.dropped


def test_resample_window_and_errors(env: Environment) -> None:
    result = load_ais_baseline(
        CSV, 12, env=env, window=("2024-07-15T14:30:00Z", "2024-07-15 15:30:00")
    )  # naive ISO = UTC
    assert result.voyage.eta_h == pytest.approx(1.0)
    assert result.window_s == (T0 + 1800.0, T0 + 5400.0)
    assert len(result.gaps) == 1  # 14:50-15:10 lies inside the window
    assert result.route_xy_m.shape[0] == 2 + int(
        np.count_nonzero((result.track.time_s > T0 + 1800) & (result.track.time_s < T0 + 5400))
    )
    late = load_ais_baseline(CSV, 6, env=env, window=(T0 + 4800, None))
    assert late.gaps == () and late.voyage.eta_h == pytest.approx(2400 / 3600)
    with pytest.raises(MuteError, match=r"sample_outbound\.csv: .*outside the track"):
        load_ais_baseline(CSV, 12, window=("2024-07-15T13:00:00Z", None))
    with pytest.raises(MuteError, match="window is empty"):
        load_ais_baseline(CSV, 12, window=(T0 + 600, T0 + 600))


# --------------------------------------------------------------------- CSV forms
def test_marinecadastre_headers_and_mmsi_filter(tmp_path: Path) -> None:
    lines = [ln for ln in CSV.read_text().splitlines() if not ln.startswith("#")]
    rows = [ln.split(",") for ln in lines[1:]]
    header = "MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName\n"
    body = "".join(f"{m},{t.rstrip('Z')},{la},{lo},{s},{c},511,SAMPLE\n" for m, t, la, lo, s, c in rows)
    other = "316000001,2024-07-15T14:10:00,49.0,-123.5,8.0,90.0,90,OTHER\n"
    path = _write(tmp_path, "marinecadastre.csv", header + body + other)
    with pytest.raises(MuteError, match=r"holds 2 vessels \(MMSI 123456789, 316000001\)"):
        read_ais(path)
    read = read_ais(path, mmsi=123456789)
    assert read.skipped == {"other mmsi": 1}
    reference = read_ais(CSV).fixes
    np.testing.assert_array_equal(read.fixes.time_s, reference.time_s)
    np.testing.assert_array_equal(read.fixes.lat_deg, reference.lat_deg)
    with pytest.raises(MuteError, match="no fixes for MMSI 1"):
        read_ais(path, mmsi=1)


def test_csv_epoch_times_and_semicolons(tmp_path: Path) -> None:
    text = "time;Latitude;Longitude;Speed\n1721052000;48.7;-123.2;12\n1721052060000;48.697;-123.2;12\n"
    fixes = read_ais(_write(tmp_path, "epoch.csv", text)).fixes
    np.testing.assert_array_equal(fixes.time_s, [T0, T0 + 60])  # s and ms both understood
    assert np.all(np.isnan(fixes.cog_deg)) and np.all(fixes.mmsi == 0)


def test_unreadable_values_are_dropped_with_reasons(tmp_path: Path) -> None:
    text = (
        "timestamp,lat,lon,sog\n"
        "2024-07-15T14:00:00Z,48.70,-123.20,12\n"
        "not a time,48.70,-123.20,12\n"
        "2024-07-15T14:01:00Z,north,-123.20,12\n"
        "2024-07-15T14:02:00Z,95.0,-123.20,12\n"
        "3024-07-15T14:02:30Z,48.698,-123.20,12\n"
        "2024-07-15T14:03:00Z,48.6960,-123.20,12\n"
        "2024/07/15 14:04:00,48.6920,-123.20,102.3\n"
    )
    read = read_ais(_write(tmp_path, "bad_values.csv", text))
    cleaning = clean_track(read.fixes)
    assert list(cleaning.reasons) == ["", "no_time", "out_of_range", "out_of_range", "no_time", "", ""]
    np.testing.assert_array_equal(cleaning.track.time_s, [T0, T0 + 180, T0 + 240])
    assert np.isnan(read.fixes.sog_kn[-1])  # 102.3 kn = not available


# -------------------------------------------------------------------- NMEA forms
def _position(mmsi: int = 123456789, lat: float = 48.7, kind: int = 1) -> dict:
    return {
        "type": kind,
        "msg_type": kind,
        "mmsi": mmsi,
        "lat": lat,
        "lon": -123.2,
        "speed": 12.0,
        "course": 180.0,
    }


def test_nmea_time_forms_and_message_types(tmp_path: Path) -> None:
    from pyais import TagBlock

    s1 = _encode(_position(lat=48.70))[0]
    s2 = _encode(_position(lat=48.697, kind=2))[0]
    s3 = _encode(_position(lat=48.694, kind=3))[0]
    s18 = _encode(_position(lat=48.691, kind=18))[0]
    s19 = _encode({**_position(lat=48.688, kind=19), "shipname": "CLASS B"})[0]
    tag_ms = TagBlock.create_str(receiver_timestamp=(T0 + 240) * 1000)
    text = "\n".join([
        f"2024-07-15T14:00:00Z,{s1}",     # leading ISO time
        f"{T0 + 60} {s2}",                # leading unix time
        f"{s3},{T0 + 120}",               # trailing unix time
        f"2024-07-15 14:03:00;{s18}",     # leading naive ISO (UTC)
        f"\\{tag_ms}\\{s19}",             # tag block time in ms
        "$GPGGA,140000,4842.0,N,12312.0,W,1,08,0.9,10.0,M,,M,,*47",
        s1,                               # no time at all
    ])  # fmt: skip
    read = read_ais(_write(tmp_path, "forms.nmea", text + "\n"))
    assert read.format == "nmea"
    assert read.message_types == {1: 2, 2: 1, 3: 1, 18: 1, 19: 1}
    assert read.skipped == {"not an AIS sentence": 1}
    np.testing.assert_array_equal(read.fixes.time_s[:5], T0 + np.array([0, 60, 120, 180, 240]))
    np.testing.assert_allclose(read.fixes.lat_deg[:5], [48.70, 48.697, 48.694, 48.691, 48.688])
    assert read.vessel_names == {123456789: "CLASS B"}
    cleaning = clean_track(read.fixes)
    assert cleaning.dropped["no_time"] == 1 and len(cleaning.track) == 5


def test_nmea_multi_fragment_checksum_and_incomplete(tmp_path: Path) -> None:
    payload = _encode(_position(lat=48.70))[0].split(",")[5]
    first = _nmea_sentence(f"AIVDM,2,1,7,A,{payload[:14]},0")
    second = _nmea_sentence(f"AIVDM,2,2,7,A,{payload[14:]},0")
    other = _encode(_position(lat=48.697))[0]
    broken = other[:-2] + f"{int(other[-2:], 16) ^ 0x55:02X}"
    lonely = _nmea_sentence(f"AIVDM,2,2,3,B,{payload[14:]},0")
    text = "\n".join([
        f"{T0} {first}",
        f"{T0 + 1} {other}",  # a single-fragment message between the fragments
        f"{T0 + 5} {second}",
        f"{T0 + 60} {broken}",
        f"{T0 + 90} {lonely}",
        f"{T0 + 120} {_nmea_sentence('AIVDM,2,1,4,A,' + payload[:14] + ',0')}",
    ])  # fmt: skip
    read = read_ais(_write(tmp_path, "fragments.nmea", text))
    assert read.skipped == {"bad checksum": 1, "incomplete multi-part message": 2}
    assert len(read.fixes) == 2
    np.testing.assert_allclose(sorted(read.fixes.lat_deg), [48.697, 48.70])
    assert read.fixes.time_s[1] == T0  # the reassembled message keeps the first fragment's time


def test_parse_time_forms() -> None:
    assert parse_time("2024-07-15T14:00:00Z") == T0
    assert parse_time("2024-07-15T16:00:00+02:00") == T0
    assert parse_time("2024/07/15 14:00:00") == T0
    assert parse_time(f"{T0}.5") == T0 + 0.5
    assert parse_time(f"{T0 * 1000}") == T0
    assert parse_time("yesterday") is None and parse_time("") is None


# ------------------------------------------------------------------ outlier logic
def _straight(n: int = 12, dt: float = 30.0, kn: float = 12.0) -> tuple[np.ndarray, np.ndarray]:
    t = T0 + dt * np.arange(n)
    y = 5_380_000.0 + kn * KNOT_M_S * dt * np.arange(n)
    return t, y


def _fixes_from_xy(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> AisFixes:
    from mute_console.data.geo import utm_to_lonlat

    lon, lat = utm_to_lonlat(x, y)
    return AisFixes.from_columns(t, lat, lon, np.full(t.size, 12.0))


@pytest.mark.parametrize("bad", [[0], [11], [5], [5, 6]], ids=["first", "last", "spike", "pair"])
def test_speed_outliers(bad: list[int]) -> None:
    t, y = _straight()
    x = np.full(t.size, 480_000.0)
    x[bad] += 3000.0  # 3 km sideways in 30 s: ~190 kn
    cleaning = clean_track(_fixes_from_xy(t, x, y))
    assert list(np.flatnonzero(cleaning.reasons == "speed_outlier")) == bad
    assert len(cleaning.track) == t.size - len(bad)


def test_gaps_and_resample_of_a_straight_track() -> None:
    t, y = _straight(n=5, dt=600.0)
    t[3:] += 1200.0  # a 30-min gap between fixes 2 and 3
    y[3:] += 12.0 * KNOT_M_S * 1200.0
    fixes = _fixes_from_xy(t, np.full(t.size, 480_000.0), y)
    gaps = find_gaps(fixes, gap_s=900.0)
    assert [(g.start_s, g.end_s) for g in gaps] == [(1200.0, 3000.0)]
    assert gaps[0].distance_nm == pytest.approx(6.0, rel=1e-3)
    v = resample_track(fixes, 10)
    np.testing.assert_allclose(v.speeds_kn, 12.0, rtol=1e-3)
    assert v.tdt_nm == pytest.approx(12.0, rel=1e-3)  # 12 kn for 1 h


# ------------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("empty.csv", "", "file is empty"),
        ("blank.nmea", "\n  \n", "file is empty"),
        ("comments.csv", "# nothing here\n# at all\n", "no header or data rows"),
        ("binary.csv", bytes(range(256)) * 8, "binary data"),
        ("header_only.csv", "timestamp,lat,lon,sog\n", "header but no data rows"),
        ("no_lat.csv", "timestamp,lon,sog\n2024-07-15T14:00:00Z,-123.2,12\n", r"missing column\(s\) lat"),
        ("no_time.csv", "lat,lon,speed\n48.7,-123.2,12\n", r"missing column\(s\) time"),
        ("ragged.csv", "timestamp,lat,lon,sog\n1,2,3,4\n1,2,3,4,5,6,7\n", "malformed CSV: .*line 3"),
        ("long_row.csv", "timestamp,lat,lon,sog\n1,2,3,4,5\n1,2,3,4\n", "more fields than the header"),
        ("garbage.nmea", "!AIVDM,this,is\n!AIVDM,not,an,ais,file\n", "no AIVDM/AIVDO sentences"),
        ("static_only.nmea", "", "no AIS position reports"),
        ("untimed.nmea", "", r"0 valid fix\(es\) left of 2 after cleaning \(dropped: 2 no_time\)"),
        ("one.csv", "timestamp,lat,lon,sog\n2024-07-15T14:00:00Z,48.7,-123.2,12\n", r"1 valid fix\(es\)"),
    ],
)
def test_bad_files_raise_one_line_errors(
    tmp_path: Path, name: str, content: str | bytes, message: str
) -> None:
    if name == "static_only.nmea":
        content = "\n".join(_encode({"type": 5, "mmsi": 1, "shipname": "X"}))
    elif name == "untimed.nmea":
        content = "\n".join(_encode(_position()) + _encode(_position(lat=48.71)))
    path = _write(tmp_path, name, content)
    with pytest.raises(MuteError, match=message) as info:
        load_ais_baseline(path, 10)
    text = str(info.value)
    assert "\n" not in text and str(path) in text


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(MuteError, match=r"AIS file not found: .*nowhere\.csv"):
        read_ais(tmp_path / "nowhere.csv")


# ---------------------------------------------------------------------- scenario
def test_ais_scenario_baseline(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1-ais-sample.yaml")
    assert scenario.baseline.kind == "ais" and scenario.baseline.tdt_nm is None
    v = baseline_voyage(scenario, env, read_ais)
    assert (v.label, v.synthetic, v.n_legs) == ("baseline (AIS)", False, scenario.voyage.n_legs)
    assert v.eta_h == pytest.approx(scenario.voyage.eta_h)
    assert 23.0 < v.tdt_nm < 25.0
    for point, xy in ((scenario.voyage.departure, v.xy_m[0]), (scenario.voyage.destination, v.xy_m[-1])):
        px, py = lonlat_to_utm(point.lon, point.lat)
        assert np.hypot(float(px) - xy[0], float(py) - xy[1]) < 1.0
    # Same ship and whale as C1M1.
    c1m1 = load_scenario(SCENARIOS_DIR / "C1M1.yaml")
    assert scenario.ship == c1m1.ship and scenario.whales == c1m1.whales
    assert "174 kept of 180" in v.notes["fixes"]


def test_an_ais_baseline_needs_a_reader(env: Environment) -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1-ais-sample.yaml")
    with pytest.raises(MuteError, match=r"baseline kind 'ais' needs an AIS reader"):
        baseline_voyage(scenario, env)


def test_scenario_check_cli_accepts_the_ais_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    from mute_console.cli.main import main

    assert main(["scenario", "check", str(SCENARIOS_DIR / "C1M1-ais-sample.yaml")]) == 0
    assert "ais baseline" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"voyage": {"eta_h": 2.5}}, r"track lasts 2\.0000 h but voyage\.eta_h is 2\.5 h"),
        ({"voyage": {"departure": {"lat": 48.70, "lon": -123.19}}}, r"voyage\.departure is \d+\.\d+ NM from"),
        ({"baseline": {"ais_file": "ais/missing.csv"}}, r"AIS file not found: .*missing\.csv"),
    ],
)
def test_ais_scenario_mismatch_is_reported(env: Environment, change: dict, message: str) -> None:
    data = yaml.safe_load((SCENARIOS_DIR / "C1M1-ais-sample.yaml").read_text())
    for section, values in change.items():
        data[section].update(values)
    scenario = parse_scenario(data, source="t.yaml", path=SCENARIOS_DIR / "t.yaml")
    with pytest.raises(MuteError, match=message):
        baseline_voyage(scenario, env, read_ais)


def test_sample_covers_the_designed_distance() -> None:
    """The generator sails 24 NM of lane in 2 h; the imported voyage must agree (no environment)."""
    result = load_ais_baseline(CSV, 24)
    assert result.tdt_nm == pytest.approx(24.0, rel=0.01)
    assert result.tdt_nm / result.eta_h == pytest.approx(12.0, rel=0.01)
