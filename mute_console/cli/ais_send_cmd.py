"""``mute ais-send``: replay an NMEA AIS file to a UDP port in (scaled) real time, like a bridge system.

Each AIS line goes out as one datagram. The tag blocks' ``c:`` receiver times
set the pace, divided by ``--speed`` (60: an hour of AIS in a minute); lines
without a time (later fragments of a multi-part message) follow the previous
line at once. Pairs with ``mute simulate --ais-udp PORT`` or ``mute serve --live
--ais-udp PORT`` (use the same factor for ``--real-time-factor``). Ctrl-C stops it.
"""

from __future__ import annotations

import argparse

from mute_console.cli._args import int_in, positive
from mute_console.cli._output import add_json_flag, existing_file, print_json


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("ais-send", help="replay an NMEA AIS file to a UDP port in real time x --speed")
    parser.add_argument("--file", required=True, type=existing_file, help="NMEA file (!AIVDM/!AIVDO lines)")
    parser.add_argument("--port", required=True, type=int_in(1, 65535), help="UDP port to send to")
    parser.add_argument("--host", default="127.0.0.1", help="address to send to (default 127.0.0.1)")
    parser.add_argument(
        "--speed", type=positive(1e6), default=60.0, metavar="X",
        help="replay X times faster than the file's receiver times (default 60)",
    )  # fmt: skip
    add_json_flag(parser)
    parser.set_defaults(func=_send)


def _send(args: argparse.Namespace) -> int:
    from mute_console.io.ais_udp import nmea_lines, send_nmea

    lines = nmea_lines(args.file)
    result = {"file": args.file, "lines": len(lines), **send_nmea(lines, args.port, host=args.host,
                                                                  speed=args.speed)}  # fmt: skip
    if args.json:
        print_json(result)
        return 0
    print(
        f"sent {result['sent']} of {len(lines)} AIS lines to {result['to']}: {result['feed_s'] / 60:.1f} min "
        f"of AIS in {result['wall_s']:.1f} s (x{args.speed:g})"
    )
    return 0
