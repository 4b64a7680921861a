"""A real ``mute serve`` process for tests: started with SIGINT at its default, its JSON start-up read."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

MUTE = [sys.executable, "-m", "mute_console.cli.main"]
"""The CLI as a subprocess command."""


@contextmanager
def serve_process(
    argv: list[str], start_timeout_s: float = 180.0
) -> Iterator[tuple[subprocess.Popen[str], dict[str, Any]]]:
    """Run ``mute serve`` with ``argv`` (it must include ``--json``); yield the process and its start-up JSON.

    SIGINT is restored to its default in the child, so it stops on Ctrl-C even when the tests run in
    a background job. The process is killed on the way out if it is still running.
    """
    proc = subprocess.Popen(
        [*MUTE, "serve", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        assert proc.stdout is not None
        lines: list[str] = []
        deadline = time.monotonic() + start_timeout_s
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if line.rstrip() == "}":
                break
        yield proc, json.loads("".join(lines))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
