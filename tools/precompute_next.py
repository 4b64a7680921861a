"""Precompute the next default TL table: surface images at both ends, surface depths, seabed by region.

Resumable: rerun after an interruption. Writes assets/tl_table_next.nc (parts in
assets/tl_table_next.nc.parts/, kept after assembly) so the shipped table stays usable until this
one is done.
"""

from __future__ import annotations

import sys

from mute_console.acoustics.tl_table.pipeline import precompute
from mute_console.acoustics.tl_table.settings import DEFAULT_TL_SETTINGS

NEXT = DEFAULT_TL_SETTINGS.with_changes(
    depths_m=(1.0, 2.0, 4.0, 8.0, 12.0, 20.0, 30.0, 50.0, 75.0, 100.0),
    model_options=(
        ("beams", 8000),
        ("fan_split_deg", 30.0),
        ("method", "arrivals"),
        ("steep_beam_ratio", 0.25),
    ),
    mode="image",
    seabed_model="salish-sea-regions",
)

if __name__ == "__main__":
    workers = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    # keep_parts: landing re-assembles the table from its parts once the code around it is final
    report = precompute(NEXT, "assets/tl_table_next.nc", workers=workers, keep_parts=True)
    print(report.to_dict())
