"""Live AIS over UDP: the NMEA decoder, the receiver, the twin feed, ``mute ais-send`` and
``mute simulate --ais-udp`` driven by a UDP sender replaying the shipped sample.

Every test binds its own free port; every wait is bounded.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from pyais import encode_dict

from mute_console.cli.main import main
from mute_console.errors import MuteError
from mute_console.io.ais_udp import AisDecoder, AisUdpReceiver, nmea_lines, send_nmea, twin_feed
from mute_console.paths import PROJECT_ROOT, SCENARIOS_DIR
from mute_console.sim.state import TwinState, VesselReport

SAMPLE = SCENARIOS_DIR / "ais" / "sample_outbound.nmea"
OWN_MMSI = 123456789
"""The sample's (synthetic) vessel."""
OTHER_MMSI = 316000001
MUTE = [sys.executable, "-m", "mute_console.cli.main"]
RUN_TIMEOUT_S = 240.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(predicate: Any, timeout_s: float = 20.0, what: str = "condition") -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def other_vessel_lines(lat: float = 48.60, lon: float = -123.22) -> list[str]:
    """A tanker (type 80, 200 m) at 12 kn: one type 5 (2 fragments) and one position report."""
    static = encode_dict(
        {"type": 5, "mmsi": OTHER_MMSI, "shipname": "TEST TANKER", "ship_type": 80, "to_bow": 150,
         "to_stern": 50, "to_port": 15, "to_starboard": 15}, sentence_type="VDM", seq_id=7,
    )  # fmt: skip
    position = encode_dict(
        {"type": 1, "mmsi": OTHER_MMSI, "lat": lat, "lon": lon, "speed": 12.0, "course": 160.0,
         "heading": 160}, sentence_type="VDM",
    )  # fmt: skip
    return [*static, *position]


# ----------------------------------------------------------------------------------- decoder
def test_decoder_reads_the_shipped_sample() -> None:
    decoder = AisDecoder()
    reports: list[VesselReport] = []
    for _t, line in nmea_lines(SAMPLE):
        reports += decoder.feed(line)
    c = decoder.summary()
    assert c["lines"] == 184 and c["messages"] == 182 and c["type 5"] == 2  # two 2-fragment statics
    statics = [r for r in reports if r.msg_type == 5]
    assert statics[0].name == "SYNTHETIC SAMPLE" and statics[0].ais_type == 70 and statics[0].length_m == 209
    fixes = [r for r in reports if r.has_position]
    assert len(fixes) == 179 and c["position not available"] == 1  # the injected lat 91 / lon 181
    assert all(r.mmsi == OWN_MMSI and not r.own for r in reports)
    assert fixes[0].lat == pytest.approx(48.750197) and fixes[0].sog_kn == pytest.approx(12.2)


def test_decoder_skips_and_counts_bad_input() -> None:
    t = [0.0]
    decoder = AisDecoder(fragment_timeout_s=5.0, clock=lambda: t[0])
    good = other_vessel_lines()
    bad_checksum = good[2][:-2] + ("00" if not good[2].endswith("00") else "11")
    assert decoder.feed(bad_checksum) == []
    gga = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"
    assert decoder.feed(f"hello world\n{gga}\n") == []
    assert decoder.feed(good[1]) == []  # fragment 2 without fragment 1
    assert decoder.feed(good[0]) == []  # fragment 1 ...
    t[0] = 10.0
    assert decoder.feed(good[2]) != []  # ... whose fragment 2 never came in time
    c = decoder.summary()
    assert c["bad checksum"] == 1 and c["incomplete multi-part message"] == 2
    assert c["not an AIS sentence"] + c.get("malformed sentence", 0) == 2
    # several lines in one datagram, a multi-part message across them, and !AIVDO = own ship
    own = encode_dict({"type": 1, "mmsi": 999, "lat": 48.5, "lon": -123.2, "speed": 10.0, "course": 90.0})
    reports = decoder.feed("\r\n".join([*good, *own]).encode())
    assert [(r.msg_type, r.own) for r in reports] == [(5, False), (1, False), (1, True)]
    assert reports[0].length_m == 200 and reports[0].ais_type == 80 and reports[0].name == "TEST TANKER"


# ---------------------------------------------------------------------------------- receiver
def test_receiver_decodes_datagrams_and_refuses_a_busy_port() -> None:
    got: list[VesselReport] = []
    port = free_udp_port()
    with AisUdpReceiver(port, got.append).start() as receiver:
        with pytest.raises(MuteError, match=r"--ais-udp .*port in use"):
            AisUdpReceiver(port, got.append)
        result = send_nmea(nmea_lines(SAMPLE)[:30], port, speed=1e6)
        assert result["sent"] == 30
        wait_for(lambda: len(got) == 29, what="29 reports")
        assert receiver.summary()["datagrams"] == 30
    with pytest.raises(MuteError, match="--ais-udp: cannot resolve host"):
        AisUdpReceiver(free_udp_port(), got.append, host="no-such-host.invalid")


def test_twin_feed_routes_own_ship_and_traffic() -> None:
    state = TwinState()
    handle, counts = twin_feed(state, OWN_MMSI)
    handle(VesselReport(OWN_MMSI, 1, lat=48.7, lon=-123.1, sog_kn=12.0, cog_deg=200.0))
    handle(VesselReport(OWN_MMSI, 5, name="SYNTHETIC SAMPLE"))
    handle(VesselReport(42, 1, own=True, lat=48.6, lon=-123.0, heading_deg=10.0))
    handle(VesselReport(OTHER_MMSI, 1, lat=48.5, lon=-123.2, sog_kn=11.0))
    fixes = state.take_ship_fixes()
    assert [(f.lat, f.heading_deg, f.speed_kn) for f in fixes] == [(48.7, 200.0, 12.0), (48.6, 10.0, None)]
    assert [r.mmsi for r in state.take_vessel_reports()] == [OTHER_MMSI]
    s = counts.summary()
    assert s["own_fixes"] == 2 and s["own_reports_without_position"] == 1 and s["traffic_vessels"] == 1


# ------------------------------------------------------------------------------------- CLI
def test_ais_send_replays_the_sample(capsys: pytest.CaptureFixture[str]) -> None:
    port = free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", port))
        sock.settimeout(5.0)
        code = main(["ais-send", "--file", str(SAMPLE), "--port", str(port), "--speed", "100000", "--json"])
        doc = json.loads(capsys.readouterr().out)
        assert code == 0 and doc["sent"] == doc["lines"] == 184 and doc["feed_s"] == pytest.approx(7200.0)
        assert doc["wall_s"] < 5.0
        first, _ = sock.recvfrom(65535)
    assert first.decode().startswith("\\g:1-2-1,s:SYNTH-RX1,c:1721052000*33\\!AIVDM,2,1,1,B,")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["ais-send", "--file", "/no/such.nmea", "--port", "10110"], "--file"),
        (["ais-send", "--file", str(SCENARIOS_DIR / "C1M2.yaml"), "--port", "10110"], "no AIVDM/AIVDO"),
        (["ais-send", "--file", str(SAMPLE), "--port", "70000"], "--port"),
        (["ais-send", "--file", str(SAMPLE), "--port", "10110", "--speed", "0"], "--speed"),
        (["simulate", "--scenario", str(SCENARIOS_DIR / "C1M2.yaml"), "--own-mmsi", "5"], "--own-mmsi"),
        (["simulate", "--scenario", str(SCENARIOS_DIR / "C1M2.yaml"), "--ais-udp", "0"], "--ais-udp"),
        (["serve", "--ais-udp", "10110"], "--ais-udp feeds the live twin: add --live"),
        (["serve", "--live", "--own-mmsi", "5"], "--own-mmsi"),
        (["serve", "--live", "--ais-udp", "65536"], "--ais-udp"),
    ],
)
def test_bad_ais_input_is_one_line(argv: list[str], words: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0]


def test_simulate_refuses_a_busy_ais_port(capsys: pytest.CaptureFixture[str]) -> None:
    port = free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", port))
        t0 = time.monotonic()
        code = main(["simulate", "--scenario", str(SCENARIOS_DIR / "C1M2.yaml"), "--ais-udp", str(port)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"--ais-udp {port}" in err[0] and "port in use" in err[0]
    assert time.monotonic() - t0 < 30.0  # refused before loading and planning


def test_serve_refuses_a_busy_ais_port(capsys: pytest.CaptureFixture[str]) -> None:
    port = free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", port))
        code = main(["serve", "--live", "--tl", "analytic", "--ais-udp", str(port)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"--ais-udp {port}" in err[0] and "port in use" in err[0]


# --------------------------------------------------------------------- the twin on a live feed
def ais_scenario(folder: Path) -> Path:
    """The AIS sample's scenario, made fast: fixed route, 12 legs of 10 min, DP."""
    doc = yaml.safe_load((SCENARIOS_DIR / "C1M1-ais-sample.yaml").read_text())
    doc["voyage"].update(route="fixed", n_legs=12)
    doc["optimizer"]["speed_optimizer"] = "dp"
    doc["baseline"]["ais_file"] = str(SCENARIOS_DIR / "ais" / "sample_outbound.csv")
    path = folder / "ais_small.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _interruptible() -> None:
    """A background job starts children with SIGINT ignored: give the child the default back."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


Child = tuple[subprocess.Popen[str], threading.Event, list[str], threading.Thread]


def start_simulate(scenario: Path, port: int, *extra: str) -> Child:
    """``mute simulate --ais-udp`` in a child; the event is set when it listens, stderr lines collected."""
    proc = subprocess.Popen(
        [*MUTE, "simulate", "--scenario", str(scenario), "--tl", "analytic", "--no-progress",
         "--ais-udp", str(port), "--json", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=PROJECT_ROOT,
        env={**os.environ, "MUTE_TRACEBACK": "0"}, preexec_fn=_interruptible,
    )  # fmt: skip
    listening = threading.Event()
    lines: list[str] = []

    def read() -> None:
        assert proc.stderr is not None
        for line in proc.stderr:
            lines.append(line)
            if "listening for AIS" in line:
                listening.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return proc, listening, lines, reader


def finish(proc: subprocess.Popen[str], reader: threading.Thread, timeout_s: float = RUN_TIMEOUT_S) -> str:
    """Wait for the child (killed after ``timeout_s``) and return its stdout (its stderr is the reader's)."""
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise AssertionError(f"mute simulate did not finish within {timeout_s:g} s") from None
    assert proc.stdout is not None
    out = proc.stdout.read()
    reader.join(10.0)  # the stderr reader takes the last lines
    return out


@pytest.mark.slow
def test_udp_sender_drives_the_ship_and_traffic_is_metered(tmp_path: Path) -> None:
    """The sample replayed at x650 to a twin paced at x600: the own ship follows it; a tanker is heard."""
    port = free_udp_port()
    steps = tmp_path / "steps.csv"
    proc, listening, err, reader = start_simulate(ais_scenario(tmp_path), port, "--own-mmsi", str(OWN_MMSI),
                                          "--real-time-factor", "600", "--log", str(steps))  # fmt: skip
    try:
        assert listening.wait(RUN_TIMEOUT_S), "".join(err)
        lines = nmea_lines(SAMPLE)
        other = [(None, line) for line in other_vessel_lines()]
        # the sample's last fix is the voyage's end: fed a little faster than the twin runs, so the
        # arrival fix reaches the twin before it stops even when the sender wakes late
        sent = send_nmea([*lines[:3], *other, *lines[3:]], port, speed=650.0)
        out = finish(proc, reader)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, "".join(err)
    doc = json.loads(out)
    ais = doc["ais"]
    assert sent["sent"] == 184 + 3 and ais["datagrams"] == 187 and ais.get("bad checksum", 0) == 0
    assert ais["own_fixes"] == 179 and ais["traffic_vessels"] == 1
    assert doc["external_fixes"] >= 170  # fixes after the voyage's end are not taken
    last = AisDecoder().feed(lines[-1][1])[0]
    assert ais["last_own_fix"] == pytest.approx([last.lat, last.lon], abs=1e-6)
    # the ship followed the feed except in the sample's 20-minute gap (then it rejoined a plan)
    with steps.open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["whale"] == "W1"]
    external = sum(r["external"] == "1" for r in rows) / len(rows)
    assert 0.7 <= external <= 0.95, external
    assert doc["replans"] >= 1  # "external fix feed ended" in the gap
    ship = ais["ship_final"]  # at the sample's last fix (the scenario's destination), by feed or plan
    assert (ship["lat"], ship["lon"]) == pytest.approx((last.lat, last.lon), abs=0.02)
    traffic = doc["traffic"]
    assert traffic["vessels_seen"] == 1 and traffic["in_objective"] is False
    assert all(v > 0 for v in traffic["per_whale_sel_db"].values())
    assert any("vessel 316000001 seen on AIS" in n["message"] for n in doc["notices"])


@pytest.mark.slow
def test_sigint_stops_a_live_run_cleanly(tmp_path: Path) -> None:
    port = free_udp_port()
    proc, listening, err, reader = start_simulate(ais_scenario(tmp_path), port)  # real time: 2 h
    try:
        assert listening.wait(RUN_TIMEOUT_S), "".join(err)
        send_nmea(nmea_lines(SAMPLE)[:10], port, speed=1e5)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        finish(proc, reader, 30.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert any(line.strip() == "interrupted" for line in err) and not any("Traceback" in x for x in err)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:  # the port is free again
        again.bind(("127.0.0.1", port))


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_serve_live_listens_for_ais_and_stops_on_sigint(tmp_path: Path) -> None:
    udp, http = free_udp_port(), free_tcp_port()
    proc = subprocess.Popen(
        [*MUTE, "serve", "--live", "--scenario", str(ais_scenario(tmp_path)), "--tl", "analytic", "--port",
         str(http), "--ais-udp", str(udp), "--own-mmsi", str(OWN_MMSI), "--no-plan-cache", "--ensemble", "0",
         "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=PROJECT_ROOT,
        preexec_fn=_interruptible,
    )  # fmt: skip
    lines: list[str] = []
    errors: list[str] = []
    done = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line)
            if line.rstrip() == "}":
                done.set()

    def read_err() -> None:
        assert proc.stderr is not None
        errors.extend(proc.stderr)

    threading.Thread(target=read, daemon=True).start()
    err_reader = threading.Thread(target=read_err, daemon=True)
    err_reader.start()
    try:
        assert done.wait(RUN_TIMEOUT_S), "no startup line from mute serve"
        info = json.loads("".join(lines))
        assert info["mode"] == "live" and info["port"] == http and info["ais"] == f"udp://127.0.0.1:{udp}"
        assert send_nmea(nmea_lines(SAMPLE)[:20], udp, speed=1e5)["sent"] == 20
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60) == 0
        err_reader.join(10.0)
        err = "".join(errors)
        assert "stopping the console" in err and "Traceback" not in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:
        again.bind(("127.0.0.1", udp))
