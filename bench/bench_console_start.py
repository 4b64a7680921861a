"""Console start, as an operator sees it: ``mute serve`` launched to the plan on screen in a browser.

Not part of the test suite. A headless Debian Chromium (SwiftShader WebGL, launched before the clock
starts: the operator's browser is already open) polls the console's URL from the moment the
command starts; reported are the seconds from the command to

* ``url_printed_s``: the server printing its URL (the page can load);
* ``page_loaded_s``: the page answering, with viser's client loaded;
* ``panels_shown_s``: the console's panels drawn (its Legend);
* ``plan_shown_s``: the plan's status line ("new plan ...") shown in the page: scene, baseline
  and plan are there (with a warm plan cache the plan comes from it);

against the start of the bare CLI (``mute --help``) measured in the same run. Start once before
(or pass ``--warm``) so the plan cache holds the scenario's plan; ``--screenshot`` saves the page
at the moment the plan is shown (look at it: the scene must be drawn, not only the panels)::

    .venv/bin/python bench/bench_console_start.py [--scenario FILE] [--warm] [--screenshot PNG] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from mute_console.browser import CHROMIUM, CHROMIUM_ARGS

ROOT = Path(__file__).resolve().parents[1]
MUTE = Path(sys.executable).with_name("mute")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _cli_start_s() -> float:
    t = time.perf_counter()
    subprocess.run([str(MUTE), "--help"], check=True, capture_output=True)
    return time.perf_counter() - t


def start(scenario: str, screenshot: str | None, extra: list[str] | None = None) -> dict[str, Any]:
    """One ``mute serve`` start timed from the command to the plan on screen."""
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright

    os.environ.setdefault("PW_TEST_SCREENSHOT_NO_FONTS_READY", "1")
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    marks: dict[str, float] = {}
    lines: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        page = browser.new_page(viewport={"width": 1500, "height": 900})
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [str(MUTE), "serve", "--scenario", scenario, "--port", str(port), *(extra or [])],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        )  # fmt: skip

        def read(stream: Any) -> None:
            for line in stream:
                now = time.perf_counter() - t0
                lines.append(line.rstrip())
                if "MUTE console on" in line:
                    marks.setdefault("url_printed_s", now)
                if "replan done" in line:
                    marks.setdefault("plan_in_server_s", now)

        readers = [threading.Thread(target=read, args=(s,), daemon=True) for s in (proc.stdout, proc.stderr)]
        for r in readers:
            r.start()
        try:
            while True:  # a TCP connect per poll: cheap for the server, unlike a page load
                if proc.poll() is not None:
                    raise SystemExit("mute serve stopped:\n" + "\n".join(lines[-20:]))
                if time.perf_counter() - t0 > 600.0:
                    raise SystemExit("the console did not come up in 10 min")
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
                except OSError:
                    time.sleep(0.05)
                    continue
                try:
                    page.goto(url, wait_until="load", timeout=30_000)
                    break
                except PlaywrightError:
                    time.sleep(0.1)
            marks["page_loaded_s"] = time.perf_counter() - t0
            page.get_by_text("Legend", exact=True).first.wait_for(timeout=600_000)
            marks["panels_shown_s"] = time.perf_counter() - t0
            page.get_by_text("new plan (", exact=False).first.wait_for(timeout=600_000)
            marks["plan_shown_s"] = time.perf_counter() - t0
            if screenshot:
                page.screenshot(path=screenshot)
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
            browser.close()
    cached = any("from the plan cache" in ln for ln in lines)
    return {**marks, "plan_from_cache": cached}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "C1M2.yaml"))
    ap.add_argument("--warm", action="store_true", help="start once first so the plan cache holds the plan")
    ap.add_argument("--screenshot", default=None, help="save the page when the plan is shown")
    ap.add_argument("--serve-args", default="", help="more `mute serve` options, e.g. '--ensemble 0'")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    extra = args.serve_args.split()
    if not CHROMIUM.is_file() and shutil.which("chromium") is None:
        raise SystemExit("needs Debian chromium (tools/ensure-chromium.sh)")
    if args.warm:
        start(args.scenario, None, extra)
    cli_s = _cli_start_s()
    run = start(args.scenario, args.screenshot, extra)
    result = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "load": os.getloadavg()},
        "scenario": Path(args.scenario).stem,
        "serve_args": extra,
        "cli_start_s": cli_s,
        **run,
        "ratio_plan_shown_vs_cli_start": run["plan_shown_s"] / cli_s,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    source = "from the cache" if run["plan_from_cache"] else "planned"
    url_s = run.get("url_printed_s", float("nan"))
    print(
        f"console start ({result['scenario']}, plan {source}, load {result['machine']['load'][0]:.1f}): "
        f"URL printed {url_s:.1f} s, page loaded {run['page_loaded_s']:.1f} s, "
        f"panels {run['panels_shown_s']:.1f} s, "
        f"plan shown {run['plan_shown_s']:.1f} s (target 5: <= 10 s); "
        f"bare CLI start {cli_s:.1f} s (x{result['ratio_plan_shown_vs_cli_start']:.1f})"
    )


if __name__ == "__main__":
    main()
