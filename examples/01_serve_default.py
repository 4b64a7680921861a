"""01 - Serve the operator console on the default scenario (what ``make run`` starts).

Equivalent to ``mute serve --scenario scenarios/C1M2.yaml``. Open the printed
URL in a browser (several tabs share one state). The console is up at once;
the C1M2 plan (BIT* route + the paper's GA, 1-2 min on 2 cores) is computed
in the background with its progress in the What-if panel, then kept in the
plan cache (``.cache/console_plans``) so the next start shows it at once.
Ctrl-C stops.

    .venv/bin/python examples/01_serve_default.py [--port 8080] [--tl analytic]
"""

from __future__ import annotations

import sys

from mute_console.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["serve", "--scenario", "scenarios/C1M2.yaml", *sys.argv[1:]]))
