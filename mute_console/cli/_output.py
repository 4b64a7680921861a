"""Shared CLI helpers: ``--json`` emission and the flags several commands share."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np


def add_json_flag(parser: argparse._ActionsContainer) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as JSON on stdout")


def add_tl_flags(parser: argparse.ArgumentParser) -> None:
    """``--tl`` (which transmission-loss field) and ``--tl-table`` (which table file)."""
    from mute_console.acoustics.tl_field import FIELD_CHOICES

    parser.add_argument(
        "--tl",
        choices=FIELD_CHOICES,
        default="auto",
        help="propagation: bellhop (table surrogate), analytic (floor), auto (bellhop if the table exists)",
    )
    parser.add_argument(
        "--tl-table", type=existing_file, default=None, help="TL table file (default: assets/tl_table.nc)"
    )


def existing_file(text: str) -> str:
    """argparse ``type`` of an input file option: the path must name an existing regular file."""
    from mute_console.outputs import short

    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"no such file: {short(text, 200)}")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"not a regular file: {short(text, 200)}")
    return text


def existing_path(text: str) -> Path:
    """As :func:`existing_file`, as a :class:`~pathlib.Path`."""
    return Path(existing_file(text))


def tl_field_from_args(args: argparse.Namespace, source_depth_m: float = 6.0) -> Any:
    """The TL field ``--tl``/``--tl-table`` ask for; says so on stderr when ``auto`` falls back.

    ``auto`` without the shipped table uses the analytic floor, with a one-line warning (a fallback
    is never silent); a ``--tl-table`` that is named is always used, or is an error.
    """
    from mute_console.acoustics.tl_field import field_by_name
    from mute_console.acoustics.tl_table.store import DEFAULT_TABLE_PATH

    name = getattr(args, "tl", "auto")
    table = getattr(args, "tl_table", None)
    if name == "auto" and table is not None:
        name = "bellhop"  # a named table is meant to be used
    if name == "auto" and not Path(DEFAULT_TABLE_PATH).is_file():
        print(
            f"warning: no TL table at {DEFAULT_TABLE_PATH}; using the analytic propagation floor "
            "(run `mute tl precompute`, or give --tl analytic to silence this)",
            file=sys.stderr,
        )
    return field_by_name(name, source_depth_m, table)


def _default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _clean(obj: Any) -> Any:
    """Replace non-finite floats by None so the output is strict JSON."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def print_json(obj: Any) -> None:
    text = json.dumps(obj, default=_default)
    sys.stdout.write(json.dumps(_clean(json.loads(text)), indent=2) + "\n")


def add_ais_flags(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    """``--ais-udp PORT``, ``--ais-host``, ``--own-mmsi N``, ``--traffic-in-objective`` (a live AIS feed).

    ``prefix`` starts each help text (``"live: "`` where the flags only apply to a live run).
    """
    from mute_console.cli._args import int_in

    parser.add_argument(
        "--ais-udp", type=int_in(1, 65535), default=None, metavar="PORT",
        help=f"{prefix}listen for AIS (NMEA !AIVDM/!AIVDO) on this UDP port; own ship drives the twin",
    )  # fmt: skip
    parser.add_argument("--ais-host", default="127.0.0.1", help="AIS: address to listen on (127.0.0.1)")
    parser.add_argument(
        "--own-mmsi", type=int_in(1, 999_999_999), default=None, metavar="N",
        help="MMSI of the own ship in the AIS feed (default: !AIVDO sentences only)",
    )  # fmt: skip
    parser.add_argument(
        "--traffic-in-objective", action="store_true",
        help=f"{prefix}count other vessels' noise in the whales' SEL and J_s (default: reported apart)",
    )  # fmt: skip
