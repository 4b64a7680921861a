"""``mute serve``: argument errors, the non-local bind warning, a real server started and stopped."""

from __future__ import annotations

import signal
import socket
import urllib.request
from pathlib import Path

import pytest
from serve_process import serve_process

from mute_console.cli.main import main
from mute_console.cli.serve_cmd import check_host


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["serve", "--replay", "no/such.mcap"], "--replay: no such file"),
        (["serve", "--port", "70000"], "--port"),
        (["serve", "--scenario", "no/such.yaml", "--tl", "analytic"], "scenario file not found"),
        (["serve", "--plan", "no/plan.json"], "--plan: no such file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and needle in err[0]


def test_replay_cannot_be_live(recording: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["serve", "--replay", str(recording), "--ros"]) == 2
    assert "cannot be combined" in capsys.readouterr().err


def test_only_loopback_binds_quietly() -> None:
    assert check_host("127.0.0.1") is None and check_host("localhost") is None
    warning = check_host("0.0.0.0")
    assert warning is not None and "no authentication" in warning


def test_serve_starts_warns_on_a_public_bind_and_stops(recording: Path) -> None:
    port = free_port()
    argv = ["--replay", str(recording), "--host", "0.0.0.0", "--port", str(port)]
    argv += ["--json", "--tl", "analytic"]
    with serve_process(argv) as (proc, info):
        assert info["mode"] == "replay" and info["port"] == port and info["replay"] == str(recording)
        page = urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30).read()
        assert b"<html" in page.lower()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60) == 0
        assert proc.stderr is not None
        err = proc.stderr.read()
        assert "warning: binding to 0.0.0.0" in err and "Traceback" not in err
