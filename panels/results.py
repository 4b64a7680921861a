"""Results panel: the J_s table, the plan history and uPlot charts of the voyage shown.

The J_s table compares the plan with its own baseline (or a recording with
its planned baseline), in dB re 1 uPa^2 h; the plan history compares the
current, previous and pinned plans with one fixed reference baseline
(:class:`~mute_console.console.history.PlanHistory`). Charts: speed profile
(kn), broadband received level per whale (dB re 1 uPa, with the reference
thresholds dashed) and cumulative SEL per whale (dB re 1 uPa^2 h), against
time (h). "No path" samples are gaps, axes span the real levels only, and
hovering one chart shows the same time on all three (a synced cursor). The
charts are rebuilt when the voyage changes, not while scrubbing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
from numpy.typing import NDArray

from mute_console.console.access import AccessDenied
from mute_console.console.levels import REFERENCE_LEVELS, as_gaps, axis_range_db, heard
from mute_console.console.series import ResultSeries
from mute_console.errors import MuteError
from panels.per_client import TabElement

if TYPE_CHECKING:
    from scene.app import ConsoleApp

VOYAGE_COLOURS: dict[str, str] = {"baseline": "#495057", "optimal": "#d6336c", "recorded": "#d6336c"}
VOYAGE_DASH: dict[str, list[int]] = {"baseline": [6, 4]}
WHALE_COLOURS: tuple[str, ...] = ("#1c7ed6", "#37b24d", "#f59f00", "#ae3ec9", "#e8590c", "#0ca678", "#495057")
REFERENCE_COLOUR = "#c92a2a"
CURSOR_SYNC_KEY = "mute-time"

Chart = tuple[tuple[NDArray[np.float64], ...], tuple[dict[str, Any], ...], tuple[float, float] | None]


def results_markdown(series: ResultSeries | None) -> str:
    """Title line and the J_s table (dB re 1 uPa^2 h)."""
    if series is None:
        return "*no plan yet: planning runs in the background (see What-if)*"
    return f"{series.title}\n\n{series.table_markdown()}"


def runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Start and end (exclusive) of every run of True in ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(d[::2], d[1::2], strict=True)]


def whale_lines(values: NDArray[np.float64], whale_ids: tuple[str, ...]) -> tuple[list[NDArray], list[dict]]:
    """One chart series per run of real levels of each whale (uPlot draws NaN joined, not as a gap)."""
    ys: list[NDArray[np.float64]] = []
    configs: list[dict[str, Any]] = []
    for i, wid in enumerate(whale_ids):
        v = as_gaps(values[i])
        for a, b in runs(heard(v)):
            y = np.full(v.shape, np.nan)
            y[a:b] = v[a:b]
            ys.append(y)
            configs.append({"label": wid, "stroke": WHALE_COLOURS[i % len(WHALE_COLOURS)], "width": 1.5})
    return ys, configs


def chart_data(series: ResultSeries) -> dict[str, Chart]:
    """``{chart: (data arrays, uPlot series configs, y range)}`` for the speed, level and SEL charts."""
    out: dict[str, Chart] = {}
    names = list(series.speed_kn)
    x = np.asarray(series.speed_t_h, float)
    ok = np.isfinite(x)
    out["speed"] = (
        (x[ok], *(np.asarray(series.speed_kn[n], float)[ok] for n in names)),
        (
            {"label": "t (h)"},
            *(
                {
                    "label": n,
                    "stroke": VOYAGE_COLOURS.get(n, "#d6336c"),
                    "width": 2,
                    **({"dash": VOYAGE_DASH[n]} if n in VOYAGE_DASH else {}),
                }
                for n in names
            ),
        ),
        None,
    )
    t = np.asarray(series.t_h, float)
    for chart, values in (("received", series.received_db), ("sel", series.cumulative_sel_db)):
        v = np.asarray(values, dtype=float)
        ys, configs = whale_lines(v, series.whale_ids)
        lo, hi = axis_range_db(v)
        if chart == "received":
            for ref in REFERENCE_LEVELS:
                ys.append(np.full(t.shape, ref.level_db))
                configs.append(
                    {"label": f"{ref.level_db:g} dB", "stroke": REFERENCE_COLOUR, "width": 1, "dash": [4, 4]}
                )
                lo, hi = min(lo, ref.level_db - 5.0), max(hi, ref.level_db + 5.0)
        if not ys:
            continue
        out[chart] = ((t, *ys), ({"label": "t (h)"}, *configs), (lo, hi))
    return out


def whale_legend_html(series: ResultSeries) -> str:
    """Colour key of the level charts (the charts' own legends are hidden: a whale may be several lines)."""
    keys = " ".join(
        f'<span style="color:{WHALE_COLOURS[i % len(WHALE_COLOURS)]}">━ {wid}</span>'
        for i, wid in enumerate(series.whale_ids)
    )
    refs = " ".join(
        f'<span style="color:{REFERENCE_COLOUR}" title="{r.citation}">┅ {r.level_db:g} dB {r.label}</span>'
        for r in REFERENCE_LEVELS
    )
    return (
        f'<div style="font-size:0.75em;padding:0 0.6em">{keys}<br>{refs}<br>'
        '<span style="color:#868e96">a gap: no sound path to the whale (behind land)</span></div>'
    )


CHART_TITLES: dict[str, tuple[str, str]] = {
    "speed": ("speed profile (kn)", "kn"),
    "received": ("received level per whale (dB re 1 uPa)", "dB re 1 uPa"),
    "sel": ("cumulative SEL per whale (dB re 1 uPa² h)", "dB re 1 uPa² h"),
}


@dataclass
class ResultsPanel:
    folder: viser.GuiFolderHandle
    table: viser.GuiMarkdownHandle
    history: viser.GuiMarkdownHandle
    pin: TabElement
    legend: viser.GuiHtmlHandle
    charts: dict[str, viser.GuiUplotHandle] = field(default_factory=dict)


def install(server: viser.ViserServer, app: ConsoleApp) -> ResultsPanel:
    session = app.session
    with server.gui.add_folder("Results") as folder:
        table = server.gui.add_markdown(results_markdown(None), order=0.0)
        with server.gui.add_folder("Plan history", order=0.1) as history_folder:
            history = server.gui.add_markdown(session.history.markdown(), order=1.0)
        legend = server.gui.add_html("", order=0.2)
    pin = app.tabs.add(
        history_folder,
        lambda g: g.add_button("Pin current plan", hint="keep it in the history for comparison", order=2.0),
        action="pin",
    )
    panel = ResultsPanel(folder, table, history, pin, legend)

    @pin.on_click
    def _(event: viser.GuiEvent) -> None:
        try:
            session.pin_plan(event.client_id)
        except AccessDenied as exc:
            app.tabs.notify(event.client_id, "Viewer", str(exc))
            return
        except MuteError as exc:
            session.state.notify("warning", str(exc))
            return
        history.content = session.history.markdown()

    def show(_s: Any = None) -> None:
        series = session.results()
        table.content = results_markdown(series)
        history.content = session.history.markdown() if session.mode != "replay" else "*replay: no plans*"
        legend.content = whale_legend_html(series) if series is not None else ""
        for h in panel.charts.values():
            h.remove()
        panel.charts.clear()
        if series is None:
            return
        with folder:
            for k, (chart, (data, configs, y_range)) in enumerate(chart_data(series).items()):
                if data[0].size < 2:
                    continue
                title, unit = CHART_TITLES[chart]
                scales: dict[str, Any] = {"x": {"time": False}}
                if y_range is not None:
                    scales["y"] = {"range": list(y_range)}
                panel.charts[chart] = server.gui.add_uplot(
                    data, configs, title=title, scales=scales,  # type: ignore[arg-type]
                    axes=({"label": "t (h)"}, {"label": unit}), aspect=1.6, order=1.0 + k,
                    cursor={"sync": {"key": CURSOR_SYNC_KEY}},  # type: ignore[typeddict-item]
                    legend={"show": chart == "speed"},
                )  # fmt: skip

    session.on_voyage_changed(show)
    show()
    return panel
