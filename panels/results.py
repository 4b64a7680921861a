"""Results panel: the J_s table (baseline, optimal, delta) and uPlot charts of the voyage shown.

Charts: speed profile (kn; baseline vs optimal, or the recorded speed),
broadband received level per whale (dB re 1 uPa) and cumulative SEL per whale
(dB re 1 uPa^2 h) along the followed voyage, against time (h). They are
rebuilt when the voyage changes (a new plan, a recording), not while
scrubbing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
from numpy.typing import NDArray

from mute_console.console.series import ResultSeries

if TYPE_CHECKING:
    from scene.app import ConsoleApp

VOYAGE_COLOURS: dict[str, str] = {"baseline": "#888888", "optimal": "#d6336c", "recorded": "#d6336c"}
WHALE_COLOURS: tuple[str, ...] = ("#1c7ed6", "#37b24d", "#f59f00", "#ae3ec9", "#e8590c", "#0ca678", "#495057")


def results_markdown(series: ResultSeries | None) -> str:
    """Title line and the J_s table (dB re 1 uPa^2 h)."""
    if series is None:
        return "*no plan yet: planning runs in the background (see What-if)*"
    return f"{series.title}\n\n{series.table_markdown()}"


def _finite_rows(x: NDArray[np.float64], ys: list[NDArray[np.float64]]) -> tuple[NDArray, list[NDArray]]:
    """Keep the samples where x and every series are finite (uPlot needs numbers)."""
    ok = np.isfinite(x)
    for y in ys:
        ok &= np.isfinite(y)
    return x[ok], [y[ok] for y in ys]


def chart_data(series: ResultSeries) -> dict[str, tuple[tuple[NDArray, ...], tuple[dict[str, Any], ...]]]:
    """``{chart: (data arrays, uPlot series configs)}`` for the speed, level and SEL charts."""
    out: dict[str, tuple[tuple[NDArray, ...], tuple[dict[str, Any], ...]]] = {}
    names = list(series.speed_kn)
    x, ys = _finite_rows(series.speed_t_h, [series.speed_kn[n] for n in names])
    out["speed"] = (
        (x, *ys),
        (
            {"label": "t (h)"},
            *({"label": n, "stroke": VOYAGE_COLOURS.get(n, "#d6336c"), "width": 2} for n in names),
        ),
    )
    for chart, values in (("received", series.received_db), ("sel", series.cumulative_sel_db)):
        x, ys = _finite_rows(series.t_h, list(np.asarray(values, dtype=float)))
        out[chart] = (
            (x, *ys),
            (
                {"label": "t (h)"},
                *(
                    {"label": wid, "stroke": WHALE_COLOURS[i % len(WHALE_COLOURS)], "width": 1.5}
                    for i, wid in enumerate(series.whale_ids)
                ),
            ),
        )
    return out


CHART_TITLES: dict[str, tuple[str, str]] = {
    "speed": ("speed profile", "kn"),
    "received": ("received level per whale", "dB re 1 uPa"),
    "sel": ("cumulative SEL per whale", "dB re 1 uPa² h"),
}


@dataclass
class ResultsPanel:
    folder: viser.GuiFolderHandle
    table: viser.GuiMarkdownHandle
    charts: dict[str, viser.GuiUplotHandle] = field(default_factory=dict)


def install(server: viser.ViserServer, app: ConsoleApp) -> ResultsPanel:
    session = app.session
    with server.gui.add_folder("Results") as folder:
        table = server.gui.add_markdown(results_markdown(None), order=0.0)
    panel = ResultsPanel(folder, table)

    def show(_s: Any = None) -> None:
        series = session.results()
        table.content = results_markdown(series)
        for h in panel.charts.values():
            h.remove()
        panel.charts.clear()
        if series is None:
            return
        with folder:
            for k, (chart, (data, configs)) in enumerate(chart_data(series).items()):
                if data[0].size < 2:
                    continue
                title, unit = CHART_TITLES[chart]
                panel.charts[chart] = server.gui.add_uplot(
                    data, configs, title=title, scales={"x": {"time": False}},
                    axes=({"label": "t (h)"}, {"label": unit}), aspect=1.6, order=1.0 + k,
                )  # fmt: skip

    session.on_voyage_changed(show)
    show()
    return panel
