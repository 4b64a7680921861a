"""Benchmark of the operator console: scrub step, initial scene payload, replan latency (C1M2).

1. **Scrub step, server side.** Time to apply one timeline step to the
   console: ``ConsoleSession.scrub(t)`` with the viser scene subscribed
   (ship pose, whale markers, labels and trails, timeline panel), against,
   in the same run, A1's ``Playback.at(t)`` alone (the baseline) and the
   headless session without a scene. The noise overlay is drawn in its own
   worker thread (never blocking a scrub); its time per map is reported
   separately. Goal: scrub step <= 50 ms.
2. **Payload.** Bytes a new browser tab receives on connecting (a raw
   websocket client of viser's protocol counts them until the server goes
   quiet), with the seabed mesh at the default and at a coarser stride, and
   the bytes of one scrub update to a connected tab (the ratio shows that
   scrubbing never resends geometry).
3. **Replan latency.** Replan pressed (``ConsoleSession.replan``) to the new
   plan in the shared state, for C1M2 with DP (``--optimizer ga`` for the
   paper's GA), against a press answered from the plan cache.

Never asserts times. Run under ``nice`` on a shared machine::

    nice -n 10 .venv/bin/python bench/bench_console.py [--optimizer dp|ga] [--skip-replan] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from mute_console.acoustics.tl_field import field_by_name
from mute_console.console.plan_cache import PlanCache
from mute_console.console.replan import plan_with_progress
from mute_console.console.session import ConsoleSession
from mute_console.data.environment import load_environment
from mute_console.paths import SCENARIOS_DIR
from mute_console.scenario import load_scenario
from mute_console.sim.playback import Playback


def _ms(samples: list[float]) -> dict[str, float]:
    s = sorted(samples)
    return {
        "median_ms": 1e3 * statistics.median(s),
        "p95_ms": 1e3 * s[int(0.95 * (len(s) - 1))],
        "max_ms": 1e3 * s[-1],
    }


def _times(n: int, end_s: float, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.0, end_s, n)


def bench_scrub(session: ConsoleSession, app: Any, plan: Any, n: int) -> dict[str, Any]:
    times = _times(n, session.t_end_s)
    playback = Playback.from_plan(plan)
    base = []
    for t in times:
        t0 = time.perf_counter()
        playback.at(float(t))
        base.append(time.perf_counter() - t0)
    headless = ConsoleSession(env=session.env, field=session.field)
    headless.open_scenario(plan.scenario, plan=False)
    headless.state.set_plan(plan)
    core = []
    for t in times:
        t0 = time.perf_counter()
        headless.scrub(float(t))
        core.append(time.perf_counter() - t0)
    app.scene.noise.set_enabled(False)  # time the overlay on its own below
    console = []
    for t in times:
        t0 = time.perf_counter()
        session.scrub(float(t))
        console.append(time.perf_counter() - t0)
    app.scene.noise.set_enabled(True)
    overlay = []
    for t in times[: max(n // 4, 5)]:
        ship, _ = playback.at(float(t))
        t0 = time.perf_counter()
        app.scene.noise.draw_now(ship)
        overlay.append(time.perf_counter() - t0)
    out = {
        "steps": n,
        "playback_at": _ms(base),
        "session_headless": _ms(core),
        "console_scrub": _ms(console),
        "noise_overlay_map": _ms(overlay),
    }
    b = out["playback_at"]["median_ms"]
    out["ratio_console_vs_playback"] = out["console_scrub"]["median_ms"] / b
    out["ratio_headless_vs_playback"] = out["session_headless"]["median_ms"] / b
    out["goal_50ms_met"] = out["console_scrub"]["p95_ms"] <= 50.0
    return out


def _received_bytes(url: str, idle_s: float = 2.0, timeout_s: float = 120.0) -> tuple[int, int, Any]:
    """Connect like a browser tab; count bytes and messages until the server is quiet for ``idle_s``."""
    import viser
    from websockets.sync.client import connect

    ws = connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
    total = frames = 0
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            msg = ws.recv(timeout=idle_s)
        except TimeoutError:
            break
        total += len(msg)
        frames += 1
    return total, frames, ws


def _drain(ws: Any, idle_s: float = 1.0) -> int:
    total = 0
    while True:
        try:
            total += len(ws.recv(timeout=idle_s))
        except TimeoutError:
            return total


def bench_payload(session: ConsoleSession, app: Any, coarse_app: Any) -> dict[str, Any]:
    ws_url = app.url.replace("http", "ws")
    initial, frames, ws = _received_bytes(ws_url)
    coarse, _, ws2 = _received_bytes(coarse_app.url.replace("http", "ws"))
    ws2.close()
    app.scene.noise.set_enabled(False)
    _drain(ws, 1.0)
    k = 20
    for t in _times(k, session.t_end_s, seed=1):
        session.scrub(float(t))
    per_scrub = _drain(ws, 2.0) / k
    app.scene.noise.set_enabled(True)
    _drain(ws, 2.0)
    ship, _ = Playback.from_plan(session.state.plan).at(0.37 * session.t_end_s)
    app.scene.noise.draw_now(ship)  # a map for a new ship position: one image update
    overlay = _drain(ws, 2.0)
    ws.close()
    mesh = app.scene.bathymetry.n_vertices
    return {
        "initial_bytes": initial,
        "initial_messages": frames,
        "seabed_vertices": mesh,
        "initial_bytes_coarse_mesh": coarse,
        "seabed_vertices_coarse": coarse_app.scene.bathymetry.n_vertices,
        "scrub_update_bytes": per_scrub,
        "noise_overlay_update_bytes": overlay,
        "ratio_scrub_vs_initial": per_scrub / initial,
    }


def bench_replan(env: Any, field: Any, scenario: Any, optimizer: str, cache_dir: Path) -> dict[str, Any]:
    cache = PlanCache(cache_dir)
    session = ConsoleSession(env=env, field=field, plan_cache=cache)
    session.options.optimizer = optimizer  # type: ignore[assignment]
    session.open_scenario(scenario, plan=False)
    got = threading.Event()
    session.state.subscribe("plan", lambda _t, p: got.set() if p is not None else None)

    def press() -> float:
        got.clear()
        t0 = time.perf_counter()
        if not session.replan(reason="bench"):
            raise SystemExit(f"replan refused: {session.state.replan.message}")
        if not got.wait(3600.0):
            raise SystemExit("replan did not finish")
        return time.perf_counter() - t0

    fresh = press()
    status = session.state.replan
    plan = session.state.plan
    cached = press()
    session.close()
    return {
        "optimizer": optimizer,
        "press_to_plan_s": fresh,
        "press_to_cached_plan_s": cached,
        "ratio_fresh_vs_cached": fresh / cached,
        "status": status.message,
        "j_s_db": plan.optimal_exposure.j_s_db,
        "delta_j_s_db": plan.delta_j_s_db,
        "plan_timings_s": plan.timings_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(SCENARIOS_DIR / "C1M2.yaml"))
    parser.add_argument("--optimizer", choices=("dp", "ga"), default="dp")
    parser.add_argument("--tl", default="analytic")
    parser.add_argument("--steps", type=int, default=200, help="scrub steps to time")
    parser.add_argument("--skip-replan", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    from scene.app import ConsoleApp

    t0 = time.perf_counter()
    env = load_environment()
    scenario = load_scenario(args.scenario)
    field = field_by_name(args.tl, scenario.environment.source_depth_m)
    cache = PlanCache()
    sc = scenario.model_copy(
        update={"optimizer": scenario.optimizer.model_copy(update={"speed_optimizer": "dp"})}
    )
    plan = cache.get(sc, field)
    if plan is None:
        plan = plan_with_progress(sc, env, field)
        cache.put(sc, field, plan)
    setup_s = time.perf_counter() - t0

    session = ConsoleSession(env=env, field=field)
    session.open_scenario(plan.scenario, plan=False)
    session.state.set_plan(plan)
    app = ConsoleApp(session, port=0)
    coarse_session = ConsoleSession(env=env, field=field)
    coarse_session.open_scenario(plan.scenario, plan=False)
    coarse_session.state.set_plan(plan)
    coarse_app = ConsoleApp(coarse_session, port=0, bathymetry_stride=10)
    result: dict[str, Any] = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "load": os.getloadavg()},
        "scenario": plan.scenario.name,
        "whales": plan.whales.n_whales,
        "propagation": field.name,
        "setup_s": setup_s,
    }
    try:
        result["scrub"] = bench_scrub(session, app, plan, args.steps)
        result["payload"] = bench_payload(session, app, coarse_app)
    finally:
        coarse_app.close()
        app.close()
    if not args.skip_replan:
        with tempfile.TemporaryDirectory() as tmp:
            result["replan"] = bench_replan(env, field, scenario, args.optimizer, Path(tmp))
    if args.json:
        print(json.dumps(result, indent=2, default=float))
        return
    s, p = result["scrub"], result["payload"]
    print(f"console benchmark: {result['scenario']} ({result['whales']} whales, {field.name} TL), "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}")  # fmt: skip
    print(f"scrub step ({s['steps']} random times), median / p95 ms:")
    for key in ("playback_at", "session_headless", "console_scrub", "noise_overlay_map"):
        print(f"  {key:20s} {s[key]['median_ms']:8.2f} / {s[key]['p95_ms']:8.2f}")
    print(f"  console scrub = {s['ratio_console_vs_playback']:.1f} x Playback.at; "
          f"goal <= 50 ms (p95): {'met' if s['goal_50ms_met'] else 'NOT met'}")  # fmt: skip
    print(f"payload: initial {p['initial_bytes'] / 1e6:.2f} MB in {p['initial_messages']} messages "
          f"(seabed {p['seabed_vertices']} vertices); coarse mesh ({p['seabed_vertices_coarse']} vertices) "
          f"{p['initial_bytes_coarse_mesh'] / 1e6:.2f} MB")  # fmt: skip
    print(f"  one scrub update {p['scrub_update_bytes'] / 1e3:.1f} kB "
          f"({p['ratio_scrub_vs_initial'] * 100:.2f} % of the initial payload); "
          f"one noise overlay update {p['noise_overlay_update_bytes'] / 1e3:.1f} kB")  # fmt: skip
    if "replan" in result:
        r = result["replan"]
        print(f"replan {r['optimizer'].upper()} press -> new plan: {r['press_to_plan_s']:.1f} s "
              f"(from the plan cache {r['press_to_cached_plan_s'] * 1e3:.0f} ms, "
              f"x{r['ratio_fresh_vs_cached']:.0f}); "
              f"J_s {r['j_s_db']:.2f} dB ({r['delta_j_s_db']:+.2f} dB)")  # fmt: skip
        print("  stages: " + ", ".join(f"{k} {v:.1f} s" for k, v in r["plan_timings_s"].items()))


if __name__ == "__main__":
    main()
