"""03 - Scrub a planned voyage without a browser: the console's headless state.

Plans a small variant of C1M2 (20 legs, 2 whales, fixed route, DP, analytic
TL: a few seconds), then moves the console's time like the timeline slider
does and prints what every view shows at that time: the ship (position,
speed, heading, source level) and each whale (received level, cumulative
SEL), plus the received-level overlay around the ship.

    .venv/bin/python examples/03_headless_scrub.py
"""

from __future__ import annotations

import numpy as np

from mute_console.acoustics.tl_field import field_by_name
from mute_console.console.noise_map import NoiseMap
from mute_console.console.replan import WhatIf, scenario_with
from mute_console.console.session import ConsoleSession
from mute_console.scenario import Scenario, load_scenario, parse_scenario


def small_c1m2() -> Scenario:
    """C1M2 with 20 legs, 2 whales, the baseline track as route and DP speeds."""
    doc = load_scenario("scenarios/C1M2.yaml").model_dump(mode="json")
    doc["voyage"].update(n_legs=20, route="fixed")
    doc["whales"]["count"] = 2
    return scenario_with(parse_scenario(doc, source="small C1M2"), WhatIf(optimizer="dp"))


def main() -> None:
    session = ConsoleSession(field=field_by_name("analytic", 6.0))
    session.open_scenario(small_c1m2())  # plans in the background
    session.replanner.wait()
    print(session.state.replan.message)
    noise = NoiseMap(session.env.grid, session.field, half_width_m=20_000.0)
    for t_h in np.linspace(0.0, session.t_end_s / 3600.0, 5):
        ship, whales = session.scrub(t_h * 3600.0)
        print(f"t {t_h:5.2f} h: ship {ship.lat:.4f} N {-ship.lon:.4f} W, {ship.speed_kn:.1f} kn, "
              f"{ship.heading_deg:.0f} deg, SL {ship.source_level_db:.1f} dB re 1 uPa m")  # fmt: skip
        for i, wid in enumerate(whales.ids):
            print(f"    {wid}: {whales.received_db[i]:.1f} dB re 1 uPa, "
                  f"SEL {whales.cumulative_sel_db[i]:.1f} dB re 1 uPa^2 h")  # fmt: skip
        raster = noise.received(ship, depth_m=10.0)
        lo, hi = np.nanmin(raster.level_db), np.nanmax(raster.level_db)
        print(f"    overlay at 10 m: {lo:.0f}-{hi:.0f} dB re 1 uPa")
    print(session.results().table_markdown())
    session.close()


if __name__ == "__main__":
    main()
