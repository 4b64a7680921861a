"""The per-waypoint schedule, and its RTZ / GPX exports read back with independent parsers."""

from __future__ import annotations

import itertools
import json
from datetime import UTC, datetime, timedelta
from pathlib import Path

import gpxpy
import numpy as np
import pytest
from lxml import etree

from mute_console.acoustics.tl_field import field_by_name
from mute_console.cli.main import main
from mute_console.io.exports import export_bytes, parse_formats
from mute_console.io.gpx import write_gpx
from mute_console.io.rtz import RTZ_NAMESPACE, write_rtz
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.plan import Plan, plan_scenario
from mute_console.planning.schedule import build_schedule, departure_time, schedule_for_plan
from mute_console.scenario import load_scenario, parse_scenario

DEPARTURE = datetime(2023, 7, 15, 8, 0, tzinfo=UTC)
NS = {"r": RTZ_NAMESPACE}


@pytest.fixture(scope="module")
def plan() -> Plan:
    scenario = load_scenario(SCENARIOS_DIR / "C1M1-fixed-route.yaml")
    doc = scenario.model_dump(mode="json")
    doc["voyage"]["departure_utc"] = "2023-07-15T08:00:00Z"
    scenario = parse_scenario(doc, path=scenario.path)
    return plan_scenario(scenario, field=field_by_name("analytic", 6.0), optimizer="dp")


def _iso(text: str) -> datetime:
    return datetime.fromisoformat(text.replace("Z", "+00:00"))


def test_schedule_rows_follow_the_voyage(plan: Plan) -> None:
    s = schedule_for_plan(plan)
    rows = s.rows
    assert s.departure_utc == DEPARTURE and s.departure_source == "scenario"
    assert rows[0].kind == "departure" and rows[0].speed_kn is None and rows[0].course_deg is None
    assert rows[-1].kind == "arrival"
    assert rows[-1].elapsed_h == pytest.approx(plan.optimal.eta_h, abs=1e-9)
    arrival = DEPARTURE + timedelta(hours=rows[-1].elapsed_h)
    assert rows[-1].eta_utc == arrival.isoformat(timespec="seconds").replace("+00:00", "Z")
    # the geodesic legs add up to the route (UTM scale error < 0.1 %), positions are the voyage's
    total = sum(r.leg_distance_nm for r in rows)
    assert total == pytest.approx(plan.route.length_nm, rel=1e-3)
    assert (rows[0].lat, rows[0].lon) == pytest.approx((49.2905, -123.09), abs=1e-6)
    # every speed change of the voyage is a waypoint, and the speed between waypoints is constant
    changes = int(np.sum(np.abs(np.diff(plan.optimal.speeds_kn)) > 1e-6))
    assert sum("speed" in r.kind for r in rows) == changes
    speeds = {round(float(v), 6) for v in plan.optimal.speeds_kn}
    assert {r.speed_kn for r in rows[1:]} <= speeds
    # leg time = leg distance / speed: the chord of the simplified (25 m) track, UTM scale 0.1 %
    for a, b in itertools.pairwise(rows[1:]):
        dt_h = b.elapsed_h - a.elapsed_h
        assert b.leg_distance_nm == pytest.approx(b.speed_kn * dt_h, rel=2e-3, abs=0.01)
    share = [r.cumulative_exposure_share for r in rows]
    assert share[0] == 0.0 and share[-1] == pytest.approx(1.0) and np.all(np.diff(share) >= 0)
    # the dense centreline is simplified to its turning points (25 m): far fewer rows than vertices
    assert len(rows) < 0.3 * len(plan.route.waypoints_xy_m) + changes
    assert set(s.to_dict()["rows"][0]) == set(s.to_dict()["columns"])
    assert s.to_csv().splitlines()[0].startswith("waypoint,name,kind,lat,lon,leg_distance_nm,course_deg")


def test_departure_defaults_to_now_in_utc(plan: Plan) -> None:
    doc = plan.scenario.model_dump(mode="json")
    doc["voyage"]["departure_utc"] = None
    scenario = parse_scenario(doc)
    now = datetime(2030, 1, 2, 3, 4, 59, tzinfo=UTC)
    assert departure_time(scenario, now) == (datetime(2030, 1, 2, 3, 4, tzinfo=UTC), "now")
    s = build_schedule(
        plan.optimal, plan.route.waypoints_xy_m, departure_time(scenario, now)[0], departure_source="now"
    )
    assert s.rows[0].eta_utc == "2030-01-02T03:04:00Z" and s.to_dict()["departure_source"] == "now"


def test_rtz_round_trip_with_lxml(plan: Plan, tmp_path: Path) -> None:
    s = schedule_for_plan(plan)
    path = write_rtz(s, tmp_path / "plan.rtz", vessel_name="Star Kirkenes", speed_range_kn=(8.0, 16.0))
    root = etree.parse(str(path)).getroot()
    assert root.tag == f"{{{RTZ_NAMESPACE}}}route" and root.get("version") == "1.1"
    assert [c.tag.split("}")[1] for c in root] == ["routeInfo", "waypoints", "schedules"]
    info = root.find("r:routeInfo", NS)
    assert info.get("vesselName") == "Star Kirkenes" and info.get("routeName")
    wps = root.findall("r:waypoints/r:waypoint", NS)
    assert len(wps) == len(s.rows)
    for wp, row in zip(wps, s.rows, strict=True):
        pos = wp.find("r:position", NS)
        assert abs(float(pos.get("lat")) - row.lat) <= 1e-6 and abs(float(pos.get("lon")) - row.lon) <= 1e-6
        assert int(wp.get("id")) == row.waypoint + 1
        leg = wp.find("r:leg", NS)
        assert (leg is None) == (row.waypoint == 0)
        if leg is not None:
            assert leg.get("geometryType") == "Loxodrome"
            assert float(leg.get("speedMax")) == pytest.approx(row.speed_kn, abs=1e-3)
    elements = root.findall("r:schedules/r:schedule/r:calculated/r:scheduleElement", NS)
    assert [int(e.get("waypointId")) for e in elements] == [r.waypoint + 1 for r in s.rows]
    assert _iso(elements[0].get("etd")) == _iso(s.rows[0].eta_utc) == DEPARTURE
    for e, row in zip(elements[1:], s.rows[1:], strict=True):
        assert _iso(e.get("eta")) == _iso(row.eta_utc)
        assert float(e.get("speed")) == pytest.approx(row.speed_kn, abs=1e-3)
    assert path.stat().st_size < 400_000  # the RTZ size limit ECDIS checkers apply


def test_gpx_round_trip_with_gpxpy(plan: Plan, tmp_path: Path) -> None:
    s = schedule_for_plan(plan)
    path = write_gpx(s, tmp_path / "plan.gpx")
    gpx = gpxpy.parse(path.read_text())
    (route,) = gpx.routes
    (track,) = gpx.tracks
    assert len(route.points) == len(track.segments[0].points) == len(s.rows)
    for p, q, row in zip(route.points, track.segments[0].points, s.rows, strict=True):
        for point in (p, q):
            assert abs(point.latitude - row.lat) <= 1e-6 and abs(point.longitude - row.lon) <= 1e-6
            assert point.time == _iso(row.eta_utc)
        assert p.name == row.name
    assert b"<rte>" in export_bytes(plan, s, "gpx")


def test_export_formats_are_checked() -> None:
    assert parse_formats("rtz, GPX,rtz") == ("rtz", "gpx")
    for bad in ("", "kml", "rtz,kml"):
        with pytest.raises(Exception, match="give rtz, gpx or rtz,gpx"):
            parse_formats(bad)


def test_plan_cli_exports_and_schedule(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    argv = ["plan", "--scenario", str(SCENARIOS_DIR / "C1M1-fixed-route.yaml"), "--optimizer", "dp"]
    argv += ["--tl", "analytic", "--no-progress", "--out", str(out), "--export", "rtz,gpx"]
    argv += ["--schedule", "json"]
    assert main([*argv, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["exports"] == {"rtz": str(out / "plan.rtz"), "gpx": str(out / "plan.gpx")}
    assert doc["schedule"]["rows"][-1]["kind"] == "arrival"
    assert doc["speed_orders"]["limits"] is None and doc["speed_orders"]["optimal"]["orders"] >= 1
    saved = json.loads((out / "plan.json").read_text())
    assert saved["schedule"]["rows"] == doc["schedule"]["rows"]
    names = sorted(p.name for p in out.iterdir())
    assert names == ["plan.csv", "plan.gpx", "plan.json", "plan.png", "plan.rtz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing written outside --out
    etree.parse(str(out / "plan.rtz"))
    gpxpy.parse((out / "plan.gpx").read_text())


def test_plan_cli_export_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["plan", "--scenario", str(SCENARIOS_DIR / "C1M1-fixed-route.yaml")]
    for argv, needle in (
        ([*base, "--export", "kml", "--out", str(tmp_path)], "kml is not a format"),
        ([*base, "--export", "rtz"], "--export needs --out"),
        ([*base, "--schedule", "xml"], "invalid choice"),
    ):
        assert main(argv) == 2
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert len(err) == 1 and err[0].startswith("error: ") and needle in err[0], err
    assert list(tmp_path.iterdir()) == []
