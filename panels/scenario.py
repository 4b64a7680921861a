"""Scenario panel: pick one of ``scenarios/``, the whale count and seed, and reload (which replans)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import viser

from mute_console.errors import MuteError
from mute_console.scenario import Scenario, list_scenarios, load_scenario

if TYPE_CHECKING:
    from scene.app import ConsoleApp


def scenario_summary(sc: Scenario | None) -> str:
    """Markdown describing a scenario (ship, speeds, ETA, whales)."""
    if sc is None:
        return "*no scenario loaded*"
    s, v, w = sc.ship, sc.voyage, sc.whales
    whales = (
        f"{w.n_whales} fixed" if w.source == "fixed" else f"{w.count} from the density model (seed {w.seed})"
    )
    return (
        f"**{sc.name}**: {s.name}, {s.je_class}, {s.length_ft:g} ft, "
        f"{s.speed_min_kn:g}-{s.speed_max_kn:g} kn, "
        f"ETA {v.eta_h:g} h, {v.n_legs} legs, route {v.route}; whales: {whales}, motion {w.motion}"
    )


@dataclass
class ScenarioPanel:
    choice: viser.GuiDropdownHandle[str]
    whales: viser.GuiNumberHandle[int]
    seed: viser.GuiNumberHandle[int]
    reload: viser.GuiButtonHandle
    summary: viser.GuiMarkdownHandle
    files: dict[str, Path]


def install(server: viser.ViserServer, app: ConsoleApp) -> ScenarioPanel:
    session = app.session
    files = {p.stem: p for p in list_scenarios(app.scenarios_dir)}
    current = session.state.scenario
    current_name = Path(current.path).stem if current is not None and current.path else None
    options = list(files) or ["(none)"]
    with server.gui.add_folder("Scenario"):
        choice = server.gui.add_dropdown(
            "Scenario", options, initial_value=current_name if current_name in files else options[0]
        )
        whales = server.gui.add_number(
            "Whales", 5, min=1, max=50, step=1, hint="whales sampled (kde scenarios)"
        )
        seed = server.gui.add_number("Seed", 0, min=0, max=1_000_000, step=1, hint="whale sampling seed")
        reload = server.gui.add_button("Reload", hint="load the scenario with these whales and plan it")
        summary = server.gui.add_markdown(scenario_summary(current))
    panel = ScenarioPanel(choice, whales, seed, reload, summary, files)

    def show(_topic: str, sc: Any) -> None:
        summary.content = scenario_summary(sc)
        if sc is None:
            return
        kde = sc.whales.source == "kde"
        whales.disabled = seed.disabled = not kde
        if kde:
            whales.value = int(sc.whales.count)  # type: ignore[misc]
            seed.value = int(sc.whales.seed)  # type: ignore[misc]
        if sc.path is not None and Path(sc.path).stem in files:
            choice.value = Path(sc.path).stem  # type: ignore[misc]

    @reload.on_click
    def _(event: viser.GuiEvent) -> None:
        client = event.client.client_id if event.client is not None else None
        path = files.get(choice.value)
        if path is None:
            session.state.notify("error", f"no scenario file {choice.value!r} in {app.scenarios_dir}")
            return
        try:
            sc = load_scenario(path)
            if sc.whales.source == "kde":
                session.open_scenario(
                    path, whale_count=int(whales.value), whale_seed=int(seed.value), client=client
                )
            else:
                session.open_scenario(path, client=client)
        except MuteError as exc:
            session.state.notify("error", " ".join(str(exc).split("\n")))

    session.state.subscribe("scenario", show)
    show("scenario", current)
    return panel
