"""``mute replay``: replay a twin recording (MCAP) headlessly and check its exposure.

Reads the recording with the MCAP reader alone, rebuilds the voyage and the
whales' tracks, recomputes every whale's received levels, SEL and J_s with
the TL field the run used (or ``--tl``), and reports them against the logged
values. Exit code 0 when everything matches within ``--tolerance-db``, 1 on a
mismatch, 2 when the file holds nothing usable. A truncated or corrupt file
is replayed as far as it goes, with ``truncated: true`` and a warning line on
stderr saying what was recovered.
"""

from __future__ import annotations

import argparse
import sys

from mute_console.cli._args import float_in
from mute_console.cli._output import add_json_flag, existing_file, print_json, tl_field_from_args


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from mute_console.acoustics.tl_field import FIELD_CHOICES

    parser = sub.add_parser(
        "replay", help="replay a recording (MCAP) headlessly: recompute SEL and J_s, compare with the log"
    )
    parser.add_argument(
        "recording", type=existing_file, help="MCAP file written by mute simulate --record (or its .partial)"
    )
    parser.add_argument(
        "--tl",
        choices=("recorded", *FIELD_CHOICES),
        default="recorded",
        help="TL field to recompute with (default: the one the recording names)",
    )
    parser.add_argument(
        "--tl-table", type=existing_file, default=None, help="TL table file (default: assets/tl_table.nc)"
    )
    parser.add_argument(
        "--tolerance-db",
        type=float_in(0, 100, "dB"),
        default=0.1,
        help="largest difference (dB) still a match (default 0.1)",
    )
    add_json_flag(parser)
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from mute_console.io.mcap_reader import load_recording
    from mute_console.sim.replay import describe_recovery, replay_exposure

    rec = load_recording(args.recording)
    field = None
    if args.tl != "recorded":
        env = (rec.scenario or {}).get("environment")
        depth = env.get("source_depth_m", 6.0) if isinstance(env, dict) else 6.0
        depth = float(depth) if isinstance(depth, int | float) and 0 < depth <= 30 else 6.0
        field = tl_field_from_args(args, depth)
    result = replay_exposure(rec, field, tolerance_db=args.tolerance_db)
    if rec.truncated:  # after the replay: a file that cannot be replayed gets its one error line only
        print(f"warning: {describe_recovery(rec)}", file=sys.stderr)
    doc = result.summary()
    if args.json:
        print_json(doc)
        return 0 if result.ok else 1
    r = doc["recording"]
    print(
        f"{doc['scenario'] or '?'} ({doc['voyage'] or '?'} voyage) from {r['path']}: "
        f"{doc['samples']} samples, "
        f"{doc['duration_h']:.2f} h, {doc['track_nm']:.2f} NM, propagation {doc['propagation_used']}"
        + (" (TRUNCATED)" if rec.truncated else "")
    )
    for w in doc["whales"]:
        print(
            f"  {w['id']}: SEL logged {w['sel_logged_db']:.2f}, recomputed {w['sel_recomputed_db']:.2f} "
            f"dB re 1 uPa^2 h ({w['delta_db']:+.3f} dB); max received {w['max_received_db']:.1f} dB re 1 uPa"
        )
    j = doc["j_s_db"]
    print(
        f"  J_s logged {j['logged']:.2f}, recomputed {j['recomputed']:.2f} dB re 1 uPa^2 h "
        f"({j['delta_db']:+.3f} dB)"
    )
    if "planned" in doc and doc["planned"].get("j_s_db") is not None:
        print(f"  planned J_s ({doc['planned']['voyage']}): {doc['planned']['j_s_db']:.2f} dB re 1 uPa^2 h")
    if result.ok:
        print(f"  replay matches the log within {args.tolerance_db:g} dB")
    else:
        for line in result.mismatches:
            print(f"  MISMATCH {line}")
    return 0 if result.ok else 1
