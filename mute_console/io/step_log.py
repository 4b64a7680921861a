"""The twin's step log (``mute simulate --log STEPS.csv``): one CSV row per simulation step and whale.

Columns (:data:`STEP_LOG_COLUMNS`): step index, time and step duration (s),
ship lat/lon (deg) and UTM 10N position (m), course (deg true), speed (kn),
broadband source level (dB re 1 uPa m), whether an external fix drove the
ship (0/1), then the whale's id, whether it was detected (0/1), its lat/lon
(deg), depth (m), broadband received level (dB re 1 uPa) and SEL since
departure (dB re 1 uPa^2 h). The ship's values repeat on every whale's row.
"""

from __future__ import annotations

import csv
from pathlib import Path

from mute_console.outputs import atomic_path
from mute_console.sim.logger import VoyageLogger

STEP_LOG_COLUMNS: tuple[str, ...] = (
    "step", "t_s", "dt_s", "ship_lat", "ship_lon", "ship_x_m", "ship_y_m", "heading_deg", "speed_kn",
    "source_level_db", "external", "whale", "detected", "whale_lat", "whale_lon", "whale_depth_m",
    "received_db", "cumulative_sel_db",
)  # fmt: skip


def write_step_log(logger: VoyageLogger, path: str | Path, complete: bool = True) -> Path:
    """Write the log's rows to ``path`` atomically; returns the file written.

    ``complete=False`` (the run stopped early) writes ``PATH.partial`` instead, so a log of an
    earlier full run at ``PATH`` is kept.
    """
    path = Path(path)
    if not complete:
        path = path.with_name(path.name + ".partial")
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(STEP_LOG_COLUMNS)
        for r in logger.records:
            s, w = r.ship, r.whales
            head = [
                r.index, f"{r.t_s:.3f}", f"{r.dt_s:.3f}", f"{s.lat:.7f}", f"{s.lon:.7f}", f"{s.x_m:.2f}",
                f"{s.y_m:.2f}", f"{s.heading_deg:.3f}", f"{s.speed_kn:.4f}", f"{s.source_level_db:.3f}",
                int(s.external),
            ]  # fmt: skip
            for j, wid in enumerate(w.ids):
                detected = bool(w.detected[j]) if j < len(w.detected) else False
                writer.writerow(
                    [
                        *head, wid, int(detected), f"{w.lat[j]:.7f}", f"{w.lon[j]:.7f}",
                        f"{w.depth_m[j]:.2f}", f"{w.received_db[j]:.4f}", f"{w.cumulative_sel_db[j]:.5f}",
                    ]
                )  # fmt: skip
    return path
