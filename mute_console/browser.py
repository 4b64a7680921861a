"""Headless Debian Chromium for the browser tests, benches and screenshots: its path and flags.

Installed by ``tools/ensure-chromium.sh`` (apt); driven by Playwright. WebGL is software
(SwiftShader), so the page draws slowly: measure frame rates there, not only server time.
"""

from __future__ import annotations

from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
"""Debian's Chromium."""

CHROMIUM_ARGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",  # as root
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
"""Flags for a headless, offline run (no GPU: software WebGL)."""
