"""MCAP recording of a twin run: ROS 2 schemas, real CDR, temporary name, killed runs, decimation."""

from __future__ import annotations

import importlib
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import recording_case
import sim_twin_case as case
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from mute_console.io.mcap_reader import load_recording
from mute_console.io.mcap_writer import McapRecorder, cdr_encoder, partial_path, ros2msg_schema
from mute_console.sim import messages as m
from mute_console.sim.replay import replay_exposure
from mute_console.sim.state import Constraints, Notice, ReplanStatus, ShipFix, TwinState, WhaleDetection


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, recording_case.BaselineRun]:
    """The whole hand-driven baseline run of the test case, recorded."""
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    state = TwinState()
    state.set_scenario(case.scenario())
    with McapRecorder(state, path, metadata={"propagation": case.field().name, "voyage": "baseline"}):
        run = recording_case.drive(state)
    return path, run


def _decoded(path: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def test_every_output_topic_has_a_ros2msg_schema_and_a_cdr_channel(recorded: tuple[Path, object]) -> None:
    path, _ = recorded
    with path.open("rb") as fh:
        reader = make_reader(fh)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2"
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == {t.name for t in m.OUTPUT_TOPICS}
    for spec in m.OUTPUT_TOPICS:
        channel = channels[spec.name]
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "cdr"
        assert schema.encoding == "ros2msg"
        assert schema.name == spec.ros_type
        assert schema.data.decode() == ros2msg_schema(spec.ros_type)
        if spec.frame_id:
            assert "MSG: std_msgs/Header" in schema.data.decode(), spec.name
    counts = summary.statistics.channel_message_counts
    run = recording_case.baseline_run()
    for topic in ("/clock", "/ship/fix", "/whales/poses", "/whales/cumulative_sel"):
        assert counts[channels[topic].id] == run.n_steps


def test_ros2msg_schema_appends_each_dependency_once_after_the_top_definition() -> None:
    text = ros2msg_schema("visualization_msgs/msg/MarkerArray")
    blocks = text.split("=" * 80 + "\n")
    assert blocks[0].rstrip("\n").endswith("Marker[] markers")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert len(names) == len(set(names))
    deps = [
        "visualization_msgs/Marker", "std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Pose",
        "geometry_msgs/Point", "geometry_msgs/Quaternion", "geometry_msgs/Vector3", "std_msgs/ColorRGBA",
        "builtin_interfaces/Duration", "sensor_msgs/CompressedImage", "visualization_msgs/UVCoordinate",
        "visualization_msgs/MeshFile",
    ]  # fmt: skip
    for dep in deps:
        assert f"MSG: {dep}" in names
    assert "MSG:" not in ros2msg_schema("std_msgs/msg/Float64")


def test_recorded_messages_decode_to_the_state_that_was_written(recorded: tuple[Path, object]) -> None:
    path, run = recorded
    assert isinstance(run, recording_case.BaselineRun)
    msgs = _decoded(path)
    origin = m.enu_origin(case.scenario())
    i = 57
    ship, whales = run.ship_state(i), run.whales_state(i)
    t_ns = round(ship.t_s * 1e9)

    def at(topic: str) -> object:
        return next(d for t, d in msgs[topic] if t == t_ns)

    fix = at("/ship/fix")
    assert fix.header.frame_id == "ship" and abs(m.stamp_to_s(fix.header.stamp) - ship.t_s) < 1e-9
    assert (fix.latitude, fix.longitude) == (ship.lat, ship.lon)
    pose = at("/ship/pose")
    assert pose.header.frame_id == "enu"
    assert pose.pose.position.x == pytest.approx(ship.x_m - origin[0], abs=1e-6)
    assert pose.pose.position.y == pytest.approx(ship.y_m - origin[1], abs=1e-6)
    assert m.heading_from_quaternion(pose.pose.orientation) == pytest.approx(ship.heading_deg, abs=1e-9)
    assert at("/ship/speed_kn").data == ship.speed_kn
    source = at("/ship/source_level")
    assert [d.label for d in source.layout.dim] == ["band_hz"]
    np.testing.assert_array_equal(source.data, ship.source_band_db)
    band = at("/whales/received_band_level")
    assert [(d.label, d.size) for d in band.layout.dim] == [("whale", 2), ("band_hz", 30)]
    np.testing.assert_array_equal(m.multi_array_values(band), whales.received_band_db)
    np.testing.assert_array_equal(at("/whales/cumulative_sel").data, whales.cumulative_sel_db)
    poses = at("/whales/poses")
    for k, p in enumerate(poses.poses):
        assert p.position.x == pytest.approx(whales.xy_m[k, 0] - origin[0], abs=1e-6)
        assert p.position.z == pytest.approx(-whales.depth_m[k])
    markers = at("/whales/markers").markers
    assert markers[0].action == m.MARKER_DELETEALL
    assert [mk.text for mk in markers if mk.ns == m.WHALE_MARKER_NS] == list(run.ids)
    assert all(mk.text.startswith(w) for mk, w in zip([mk for mk in markers if mk.ns == m.WHALE_LABEL_NS],
                                                      run.ids, strict=True))  # fmt: skip
    constraints = msgs["/planner/constraints"][0][1]
    assert '"eta_h"' in constraints.data


def test_cdr_bytes_are_ros2_cdr_that_rclpy_deserialises(recorded: tuple[Path, object]) -> None:
    from rclpy.serialization import deserialize_message, serialize_message

    path, run = recorded
    assert isinstance(run, recording_case.BaselineRun)
    raw: dict[str, bytes] = {}
    with path.open("rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages():
            raw.setdefault(channel.topic, message.data)
    ship = run.ship_state(0)
    for spec in m.OUTPUT_TOPICS:
        if spec.name not in raw:
            continue
        pkg, _, name = spec.ros_type.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
        msg = deserialize_message(raw[spec.name], cls)
        again = serialize_message(msg)  # same layout (rclpy leaves padding bytes unset, so compare sizes)
        assert len(again) == len(raw[spec.name]) and deserialize_message(again, cls) == msg, spec.name
        if spec.name == "/ship/fix":
            assert (msg.latitude, msg.longitude, msg.header.frame_id) == (ship.lat, ship.lon, "ship")
        if spec.name == "/whales/markers":
            assert [mk.text for mk in msg.markers if mk.ns == "whales"] == list(run.ids)
        if spec.name == "/whales/received_band_level":
            assert [d.label for d in msg.layout.dim] == ["whale", "band_hz"]


def test_compiled_cdr_encoder_is_byte_identical_to_mcap_ros2_support() -> None:
    run = recording_case.baseline_run()
    origin = m.enu_origin(case.scenario())
    messages = {
        **m.ship_messages(run.ship_state(3), origin),
        **m.whales_messages(run.whales_state(3), origin),
        "/clock": m.clock_message(1234.5),
        "/planner/route": m.voyage_route_message(run.voyage, origin, 12.0),
        "/planner/status": m.replan_message(ReplanStatus("running", 0.5, "ok", "eta_h changed")),
        "/planner/constraints": m.constraints_message(Constraints(12.0, 8.0, 16.0)),
        "/twin/notice": m.notice_message(Notice("warning", "baleine détectée")),
    }
    assert set(messages) == {t.name for t in m.OUTPUT_TOPICS}
    marker = {
        "header": {"frame_id": "x"}, "points": [{"x": 1.0}], "colors": [{}], "text": "é",
        "uv_coordinates": [{"u": 0.5}], "texture": {"data": b"abc"}, "mesh_file": {"data": [1, 2]},
    }  # fmt: skip
    edge = {"markers": [marker]}
    for topic, msg in messages.items():
        ros_type = m.topic_spec(topic).ros_type
        fast, generic = cdr_encoder(ros_type), cdr_encoder(ros_type, fast=False)
        assert fast is not generic
        assert fast(msg) == generic(msg), topic
        assert fast({}) == generic({}), topic  # defaults for every missing field
    marker_array = m.topic_spec("/whales/markers").ros_type
    assert cdr_encoder(marker_array)(edge) == cdr_encoder(marker_array, fast=False)(edge)


def test_recording_is_written_under_a_temporary_name_then_moved(tmp_path: Path) -> None:
    path = tmp_path / "out.mcap"
    path.write_bytes(b"an older recording")
    state = TwinState()
    seen: list[tuple[bool, bool]] = []
    with McapRecorder(state, path, metadata={"propagation": "analytic"}):
        recording_case.drive(state, steps=5, on_step=lambda i: seen.append(
            (partial_path(path).is_file(), path.read_bytes() == b"an older recording")))  # fmt: skip
    assert seen and all(p and old for p, old in seen)
    assert not partial_path(path).exists()
    assert load_recording(path).complete


_KILLED_RUN = """
import os, pickle, signal
from mute_console.io.mcap_writer import McapRecorder
from mute_console.sim.state import TwinState
scenario, steps = pickle.load(open({states!r}, "rb"))
state = TwinState()
state.set_scenario(scenario)
rec = McapRecorder(state, {path!r}, metadata={{"propagation": "analytic"}}, chunk_size=8 * 1024)
rec.open()
for ship, whales in steps:
    state.set_clock(ship.t_s)
    state.set_ship(ship)
    state.set_whales(whales)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_killed_run_leaves_a_partial_file_readable_up_to_its_last_chunk(tmp_path: Path) -> None:
    run = recording_case.baseline_run()
    states = tmp_path / "states.pickle"
    with states.open("wb") as fh:
        pickle.dump((case.scenario(), [(run.ship_state(i), run.whales_state(i)) for i in range(120)]), fh)
    path = tmp_path / "killed.mcap"
    code = _KILLED_RUN.format(states=str(states), path=str(path))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert not path.exists()
    rec = load_recording(partial_path(path))
    assert not rec.complete and rec.truncated and "footer" in (rec.problem or "")
    assert 60 <= rec.times_s.size < 120  # everything but the unfinished chunk
    n = rec.times_s.size
    np.testing.assert_allclose(rec.cumulative_sel_db[:, -1], run.exposure.cumulative_sel_db[:, n - 1])
    assert replay_exposure(rec).ok


def test_decimated_topics_keep_every_nth_message_and_the_last(tmp_path: Path) -> None:
    path = tmp_path / "dec.mcap"
    state = TwinState()
    every = {"/whales/markers": 10, "/whales/received_band_level": 7}
    with McapRecorder(state, path, metadata={"propagation": "analytic"}, every=every) as rec:
        run = recording_case.drive(state, steps=45)
    assert rec.message_counts["/whales/markers"] == 5 + 1  # 0, 10, 20, 30, 40 and the last (44)
    assert rec.message_counts["/whales/received_band_level"] == 7 + 1  # 0..42 by 7, and 44
    assert rec.message_counts["/whales/poses"] == 45
    msgs = _decoded(path)
    last = max(t for t, _ in msgs["/whales/markers"])
    assert last == round(run.samples.times_s[44] * 1e9)
    from mute_console.errors import MuteError

    with pytest.raises(MuteError, match="unknown topic"):
        McapRecorder(state, path, every={"/no/such": 2})


def test_message_helpers_are_consistent() -> None:
    for heading in (0.0, 45.0, 90.0, 181.5, 359.0):
        assert m.heading_from_quaternion(m.quaternion_from_heading(heading)) == pytest.approx(heading % 360)
    q = m.quaternion_from_heading(90.0)  # east: yaw 0
    assert (q["z"], q["w"]) == pytest.approx((0.0, 1.0))
    assert m.stamp(12.5) == {"sec": 12, "nanosec": 500_000_000}
    assert m.stamp_to_s(m.stamp(44473.752)) == pytest.approx(44473.752, abs=1e-9)
    arr = np.arange(6.0).reshape(2, 3)
    msg = m.multi_array(arr, ["whale", "band_hz"])
    assert [d["stride"] for d in msg["layout"]["dim"]] == [6, 3]
    np.testing.assert_array_equal(m.multi_array_values(msg), arr)
    route = m.route_message([0.0, 10.0, 25.0], [[0.0, 0.0], [0.0, 100.0], [100.0, 100.0]], (0.0, 0.0), 3.0)
    assert m.stamp_to_s(route["poses"][-1]["header"]["stamp"]) == 25.0  # the ETA
    headings = [m.heading_from_quaternion(p["pose"]["orientation"]) for p in route["poses"]]
    assert headings == pytest.approx([0.0, 90.0, 90.0])
    det = m.detection_from_message(m.detection_message(WhaleDetection("PAM-7", 48.5, -123.2, 12.0, 30.0)))
    assert (det.whale_id, det.depth_m, det.t_s) == ("PAM-7", 12.0, 30.0)
    fix = m.ship_fix_from_message(m.external_fix_message(ShipFix(48.6, -123.3)))
    assert (fix.lat, fix.lon, fix.t_s) == (48.6, -123.3, None)
    assert {t.name for t in m.INPUT_TOPICS} == {"/ship/external_fix", "/whales/detections"}


def test_core_modules_do_not_import_rclpy() -> None:
    code = (
        "import sys; import mute_console.io.mcap_writer, mute_console.io.mcap_reader; "
        "import mute_console.sim.replay, mute_console.sim.messages; "
        "import mute_console.cli.replay_cmd; print('rclpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
