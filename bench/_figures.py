"""Figures the propagation benches share: band TL of several models along one radial."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.propagation import RadialEnvironment


@dataclass(frozen=True)
class Curve:
    """One model's band TL (dB) ``[band, depth, range]`` and how it is drawn."""

    label: str
    tl_db: NDArray[np.float64]
    colour: str | None = None
    width: float = 1.0


def radial_tl_figure(
    path: Path,
    renv: RadialEnvironment,
    ranges_m: NDArray[np.float64],
    depths_m: NDArray[np.float64],
    bands_hz: list[float],
    show_hz: list[float],
    curves: list[Curve],
    title: str,
    suptitle: str,
) -> None:
    """Bathymetry on top, then TL against range (km) per band in ``show_hz``, receivers at 1 and 8 m."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(show_hz) + 1, 2, figsize=(11, 2.4 * (len(show_hz) + 1)), sharex=True)
    for col, z in enumerate((1.0, 8.0)):
        iz = int(np.argmin(np.abs(depths_m - z)))
        ax = axes[0, col]
        ax.fill_between(renv.range_m / 1000, renv.depth_m, renv.depth_m.max() * 1.05, color="peru")
        ax.axhline(depths_m[iz], color="k", lw=0.6, ls=":")
        ax.invert_yaxis()
        ax.set_ylabel("depth (m)")
        ax.set_title(f"{title}; receivers at {depths_m[iz]:g} m", fontsize=9)
        for row, f in enumerate(show_hz, start=1):
            ib = bands_hz.index(f)
            ax = axes[row, col]
            for c in curves:
                ax.plot(ranges_m / 1000, c.tl_db[ib, iz], label=c.label, color=c.colour, lw=c.width)
            ax.set_ylabel(f"TL {f:g} Hz band (dB)")
            ax.invert_yaxis()
            if row == 1 and col == 0:
                ax.legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("range (km)")
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
