"""Property-based robustness suite (hypothesis): hostile scenario documents, CLI numbers, AIS lines,
MCAP metadata and TL table attributes against the CLI's contract (see ``robust_contract``).

The default profile (``make test``) runs a small, derandomised set of cases; ``make fuzz`` sets
``MUTE_FUZZ_PROFILE=fuzz`` for a long random run. Every case has its own time limit.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robust_contract import CaseTimeout, check_contract, project_snapshot, time_limit

from mute_console.cli import main as cli_main
from mute_console.cli._args import Bounded
from mute_console.cli.main import build_parser, main
from mute_console.errors import MuteError
from mute_console.paths import PROJECT_ROOT, SCENARIOS_DIR

_COMMON = {
    "deadline": None,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
}
settings.register_profile("default", max_examples=25, derandomize=True, **_COMMON)
settings.register_profile("fuzz", max_examples=int(os.environ.get("MUTE_FUZZ_EXAMPLES", "400")), **_COMMON)
PROFILE = os.environ.get("MUTE_FUZZ_PROFILE", "default")
settings.load_profile(PROFILE)
CASE_TIMEOUT_S = 120.0
"""No single case may take longer (a hang); the slowest legitimate case here takes a few s."""

COUNTS: dict[str, int] = {}
"""Cases tried per test, printed at the end (the README's reliability counts)."""


def _count(name: str) -> None:
    COUNTS[name] = COUNTS.get(name, 0) + 1


@pytest.fixture(scope="module", autouse=True)
def _report_counts() -> Any:
    yield
    total = sum(COUNTS.values())
    print(f"\nrobustness cases tried ({PROFILE}): {total} " + json.dumps(COUNTS, sort_keys=True))
    report = os.environ.get("MUTE_FUZZ_REPORT")
    if report:
        Path(report).write_text(json.dumps({"profile": PROFILE, "total": total, **COUNTS}, indent=2))


@pytest.fixture
def sandbox(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Any:
    """Run in an empty folder; afterwards no file of the project may be new or changed."""
    monkeypatch.chdir(tmp_path)
    snap = project_snapshot()
    before = snap.take()
    yield tmp_path
    assert not snap.changes(before, snap.take())


def _cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        with time_limit(CASE_TIMEOUT_S):
            code = main(list(argv))
    except CaseTimeout as exc:
        pytest.fail(f"hang: mute {' '.join(argv)[:200]}: {exc}")
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------------ hostile values
HOSTILE_TEXT = st.sampled_from(
    ["", " ", "../../escaped", "/etc/passwd", "a\x00b", "x" * 300, "\U0001f40b", "nan", "inf", "1e309",
     "-0", "0x10", "${HOME}", "%s%s", "C:\\\\con", "\u202e", "- a\n- b", "{a: 1}", "&a *a"]
)  # fmt: skip
HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.text(max_size=40),
    HOSTILE_TEXT,
    st.none(),
    st.booleans(),
    st.lists(st.integers(-5, 5), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(-5, 5), max_size=2),
)


def _leaf_paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(doc, dict):
        out = [prefix] if prefix else []
        for k, v in doc.items():
            out += _leaf_paths(v, (*prefix, k))
        return out
    if isinstance(doc, list):
        out = [prefix]
        for i, v in enumerate(doc):
            out += _leaf_paths(v, (*prefix, i))
        return out
    return [prefix]


def _set(doc: Any, path: tuple[Any, ...], value: Any) -> None:
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


BASE_DOC = yaml.safe_load((SCENARIOS_DIR / "C1M1.yaml").read_text())
BASE_PATHS = _leaf_paths(BASE_DOC)


@st.composite
def scenario_documents(draw: st.DrawFn) -> bytes:
    """A shipped scenario with 1-3 fields replaced by hostile values, removed or added; bytes damaged."""
    doc = copy.deepcopy(BASE_DOC)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(BASE_PATHS))
        action = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        try:
            if action == "replace":
                _set(doc, path, draw(HOSTILE))
            elif action == "delete":
                parent = doc
                for key in path[:-1]:
                    parent = parent[key]
                del parent[path[-1]]
            else:
                parent = doc
                for key in path[:-1]:
                    parent = parent[key]
                if isinstance(parent, dict):
                    parent[draw(st.text(min_size=1, max_size=8))] = draw(HOSTILE)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier mutation removed or replaced the path
    text = yaml.safe_dump(doc, allow_unicode=True).encode("utf-8")
    if draw(st.integers(0, 4)) == 0:  # damage the bytes too
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=16)) + text[at:]
    return text


@given(document=scenario_documents())
def test_scenario_documents_meet_the_contract(
    document: bytes, sandbox: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _count("scenario documents")
    path = sandbox / "s.yaml"
    path.write_bytes(document)
    code, out, err = _cli(capsys, "scenario", "check", str(path), "--json")
    check_contract(code, out, err)
    result = json.loads(out) if out.strip() else None
    assert (result is not None and result["valid"]) if code == 0 else (result is None or not result["valid"])


# ------------------------------------------------------------------ CLI numeric arguments
def _numeric_options() -> list[tuple[tuple[str, ...], str, Bounded]]:
    found = []

    def walk(parser: argparse.ArgumentParser, words: tuple[str, ...]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, child in action.choices.items():
                    walk(child, (*words, name))
            elif isinstance(action.type, Bounded) and action.option_strings:
                found.append((words, action.option_strings[0], action.type))

    walk(build_parser(), ())
    return found


NUMERIC_OPTIONS = _numeric_options()
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda v: f"{v:g}"),
    st.integers(min_value=-(10**400), max_value=10**400).map(str),
    st.text(max_size=12),
    st.sampled_from(["nan", "inf", "-inf", "1e309", "1e-300", "0x10", "1_000", " 5", "5 ", "+3", "-0", "٣"]),
)


@given(option=st.sampled_from(NUMERIC_OPTIONS), text=NUMBER_TEXT)
def test_numeric_options_accept_only_their_range(
    option: tuple[tuple[str, ...], str, Bounded], text: str, sandbox: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _count("CLI numeric arguments")
    words, flag, kind = option
    try:
        value = kind(text)
    except argparse.ArgumentTypeError as exc:
        assert "must be" in str(exc) and len(str(exc)) < 200
        # and through the real parser: one line naming the option, before any work
        code, out, err = _cli(capsys, *words, f"{flag}={text}")
        check_contract(code, out, err)
        assert code == 2 and flag in err
        return
    assert np.isfinite(value)
    assert (value > kind.lo) if kind.lo_open else (value >= kind.lo)
    assert (value < kind.hi) if kind.hi_open else (value <= kind.hi)


# ------------------------------------------------------------------ AIS CSV / NMEA lines
AIS_CSV = (SCENARIOS_DIR / "ais" / "sample_outbound.csv").read_text().splitlines()
AIS_NMEA = (SCENARIOS_DIR / "ais" / "sample_outbound.nmea").read_text().splitlines()
CSV_FIELD = st.one_of(
    HOSTILE_TEXT, st.text(max_size=12), st.floats().map(repr), st.integers(-(10**12), 10**12).map(str)
)


@st.composite
def ais_files(draw: st.DrawFn) -> tuple[str, str]:
    """The AIS sample with some lines dropped, fields replaced, lines damaged or garbage added."""
    fmt = draw(st.sampled_from(["csv", "nmea"]))
    lines = list(AIS_CSV if fmt == "csv" else AIS_NMEA)
    for _ in range(draw(st.integers(1, 6))):
        i = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["field", "field", "cut", "drop", "garbage", "keep-few"]))
        if action == "field" and "," in lines[i]:
            parts = lines[i].split(",")
            parts[draw(st.integers(0, len(parts) - 1))] = draw(CSV_FIELD)
            lines[i] = ",".join(parts)
        elif action == "cut":
            lines[i] = lines[i][: draw(st.integers(0, len(lines[i])))]
        elif action == "drop":
            del lines[i]
        elif action == "garbage":
            lines.insert(i, draw(st.text(max_size=60)))
        elif action == "keep-few":
            keep = draw(st.integers(0, 4))
            header = [x for x in lines if x.startswith("#")][:3] + ([lines[3]] if fmt == "csv" else [])
            lines = header + lines[-keep:] if keep else header
        if not lines:
            break
    return fmt, "\n".join(lines) + "\n"


@given(ais=ais_files())
def test_ais_files_meet_the_contract(
    ais: tuple[str, str], sandbox: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _count("AIS CSV/NMEA files")
    fmt, text = ais
    folder = sandbox / "ais"
    folder.mkdir(exist_ok=True)
    (folder / f"track.{fmt}").write_text(text, encoding="utf-8", errors="surrogateescape")
    doc = yaml.safe_load((SCENARIOS_DIR / "C1M1-ais-sample.yaml").read_text())
    doc["baseline"]["ais_file"] = f"ais/track.{fmt}"
    scenario = sandbox / "s.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    code, out, err = _cli(capsys, "scenario", "check", str(scenario))
    check_contract(code, out, err)


# ------------------------------------------------------------------ MCAP metadata
@pytest.fixture(scope="module")
def small_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import recording_case

    from mute_console.io.mcap_writer import McapRecorder
    from mute_console.sim.state import TwinState

    path = tmp_path_factory.mktemp("rec") / "small.mcap"
    state = TwinState()
    with McapRecorder(state, path, metadata={"propagation": "analytic", "voyage": "baseline"}):
        recording_case.drive(state, steps=30)
    return path


META_KEYS = {
    "mute": [
        "format",
        "format_version",
        "propagation",
        "voyage",
        "enu_origin_utm_m",
        "decimation",
        "scenario",
    ],
    "mute.scenario": ["name", "enu_origin_utm_m", "scenario_json"],
    "mute.plan": ["t_s", "summary_json"],
    "mute.summary": ["message_counts", "complete", "stopped", "stopped_at_s"],
}
META_VALUE = st.one_of(
    HOSTILE_TEXT,
    st.text(max_size=40),
    st.sampled_from(
        ["[1, 2]", "[1]", "[NaN, 0]", "[1e309, 0]", '{"a": 1}', "null", "true", "false", "[]", "{"]
    ),
    HOSTILE.map(lambda v: json.dumps(v, default=str)),
)


@st.composite
def metadata_changes(draw: st.DrawFn) -> dict[str, dict[str, str]]:
    changes: dict[str, dict[str, str]] = {}
    for _ in range(draw(st.integers(1, 4))):
        name = draw(st.sampled_from([*META_KEYS, "other"]))
        key = draw(st.sampled_from(META_KEYS.get(name, ["x"])) | st.text(min_size=1, max_size=6))
        changes.setdefault(name, {})[key] = draw(META_VALUE)
    return changes


def _with_metadata(src: Path, dst: Path, changes: dict[str, dict[str, str]]) -> None:
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with src.open("rb") as fh, dst.open("wb") as out:
        reader = make_reader(fh)
        writer = Writer(out)
        writer.start(profile="ros2", library="test")
        summary = reader.get_summary()
        assert summary is not None
        schemas = {
            sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()
        }
        channels = {
            cid: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
            for cid, c in summary.channels.items()
        }
        names = set()
        for record in reader.iter_metadata():
            names.add(record.name)
            writer.add_metadata(record.name, {**record.metadata, **changes.get(record.name, {})})
        for name, values in changes.items():
            if name not in names:
                writer.add_metadata(name, values)
        for _schema, channel, message in reader.iter_messages():
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        writer.finish()


@given(changes=metadata_changes())
def test_mcap_metadata_meets_the_contract(
    changes: dict[str, dict[str, str]],
    small_recording: Path,
    sandbox: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _count("MCAP metadata")
    try:
        _with_metadata(small_recording, sandbox / "r.mcap", changes)
    except (UnicodeEncodeError, ValueError):
        return  # the MCAP writer itself cannot store this value
    code, out, err = _cli(capsys, "replay", str(sandbox / "r.mcap"), "--json")
    check_contract(code, out, err, ok_codes=(0, 1, 2))  # 1: replayed, with mismatches
    if code in (0, 1):
        doc = json.loads(out)
        assert doc["ok"] is (code == 0)


# ------------------------------------------------------------------ TL table attributes
TABLE = PROJECT_ROOT / "assets" / "tl_table.nc"
TABLE_ATTRS = ["format_version", "settings_json", "provenance_json", "provenance_info_json", "content_hash"]
ATTR_VALUE = st.one_of(
    st.text(max_size=40).filter(lambda s: "\x00" not in s),
    st.integers(-(2**31), 2**31 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["{}", "[]", "null", '{"spacing_km": -1}', "1", "2", "{" * 50]),
)


@pytest.fixture(scope="module")
def table_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not TABLE.is_file():
        pytest.skip("no shipped TL table")
    dst = tmp_path_factory.mktemp("tl") / "pristine.nc"
    shutil.copyfile(TABLE, dst)
    return dst


ATTR_NAME = st.sampled_from(TABLE_ATTRS) | st.text(min_size=1, max_size=8).filter(str.isidentifier)


@given(
    changes=st.dictionaries(ATTR_NAME, ATTR_VALUE, min_size=1, max_size=3),
    drop=st.lists(st.sampled_from(TABLE_ATTRS), max_size=2),
)
def test_tl_table_attributes_meet_the_contract(
    changes: dict[str, Any], drop: list[str], table_copy: Path, sandbox: Path
) -> None:
    import netCDF4

    from mute_console.acoustics.tl_table.store import load_tl_table

    _count("TL table attributes")
    path = sandbox / "t.nc"
    shutil.copyfile(table_copy, path)
    with netCDF4.Dataset(path, "a") as nc:
        for key in drop:
            if key in nc.ncattrs():
                nc.delncattr(key)
        for key, value in changes.items():
            nc.setncattr(key, value)
    try:
        with time_limit(CASE_TIMEOUT_S):
            table = load_tl_table(path)
    except MuteError as exc:
        assert "\n" not in str(exc).strip() and str(path) in str(exc)
        return
    except CaseTimeout:
        pytest.fail("hang loading a TL table")
    assert table.n_sources > 0 and table.depths_m.size > 0


def test_the_suite_covers_every_kind_of_input() -> None:
    # keeps the five property tests above in the default run (a rename would drop one silently)
    names = {n for n in globals() if n.startswith("test_") and n.endswith("_the_contract")}
    assert len(names) == 4 and "test_numeric_options_accept_only_their_range" in globals()
    assert len(NUMERIC_OPTIONS) >= 40
    assert cli_main.EXIT_INTERNAL not in (0, 2)
