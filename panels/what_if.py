"""What-if panel: ETA, speed bounds, planner, time budget and whale model; Replan / Cancel with progress.

ETA (h) and speed bounds (kn) are the shared state's constraints: editing
them here sets them (a bad value is refused with a notification and the
field goes back), and a change from elsewhere (another tab, a ROS parameter)
shows here. The other settings are the session's planner options. Replan
runs in the background; the progress bar and status line follow the state's
``replan`` topic.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import viser

from mute_console.sim.state import Constraints, ReplanStatus

if TYPE_CHECKING:
    from scene.app import ConsoleApp

SETTLE_S = 0.6
"""A constraint field is applied this long (s) after its last keystroke (or at Replan)."""

PLANNERS: dict[str, str | None] = {
    "scenario's own": None,
    "BIT* + GA (paper)": "ga",
    "BIT* + DP (exact)": "dp",
}
WHALE_MODELS: dict[str, str | None] = {
    "scenario's own": None,
    "static": "static",
    "linear (paper)": "linear",
    "Ornstein-Uhlenbeck": "ou",
}


@dataclass
class WhatIfPanel:
    eta: viser.GuiNumberHandle[float]
    speed_min: viser.GuiNumberHandle[float]
    speed_max: viser.GuiNumberHandle[float]
    planner: viser.GuiDropdownHandle[str]
    budget: viser.GuiNumberHandle[float]
    whale_model: viser.GuiDropdownHandle[str]
    replan: viser.GuiButtonHandle
    cancel: viser.GuiButtonHandle
    progress: viser.GuiProgressBarHandle
    status: viser.GuiMarkdownHandle


def status_markdown(status: ReplanStatus) -> str:
    """One line on the planner's state."""
    if status.state == "idle":
        return "planner idle"
    if status.state == "running":
        return f"planning ({status.progress * 100:.0f} %): {status.message}"
    return f"{status.state}: {status.message}"


def install(server: viser.ViserServer, app: ConsoleApp) -> WhatIfPanel:
    session = app.session
    state = session.state
    c = state.constraints or Constraints(12.0, 8.0, 16.0)
    with server.gui.add_folder("What-if"):
        eta = server.gui.add_number("ETA (h)", float(c.eta_h), min=0.5, max=99.0, step=0.01)
        speed_min = server.gui.add_number(
            "Min speed (kn)", float(c.speed_min_kn), min=0.0, max=39.0, step=0.1
        )
        speed_max = server.gui.add_number(
            "Max speed (kn)", float(c.speed_max_kn), min=0.5, max=40.0, step=0.1
        )
        planner = server.gui.add_dropdown("Planner", list(PLANNERS), initial_value="scenario's own")
        budget = server.gui.add_number(
            "GA budget (s)", 60.0, min=1.0, max=3600.0, step=1.0, hint="speed optimiser time budget (GA)"
        )
        whale_model = server.gui.add_dropdown(
            "Whale model", list(WHALE_MODELS), initial_value="scenario's own"
        )
        replan = server.gui.add_button("Replan", color="green", hint="plan the voyage with these settings")
        cancel = server.gui.add_button("Cancel", color="red", disabled=True, hint="stop the running replan")
        progress = server.gui.add_progress_bar(0.0, animated=False)
        status = server.gui.add_markdown(status_markdown(state.replan))
    panel = WhatIfPanel(
        eta, speed_min, speed_max, planner, budget, whale_model, replan, cancel, progress, status
    )

    fields = {"eta_h": eta, "speed_min_kn": speed_min, "speed_max_kn": speed_max}

    def show_constraints(_topic: str, new: Any) -> None:
        if new is None:
            return
        for name, handle in fields.items():
            handle.value = float(getattr(new, name))

    lock = threading.Lock()
    timer: list[threading.Timer | None] = [None]

    def apply_fields() -> None:
        """Set the constraints the fields changed (together); refused values go back."""
        with lock:
            if timer[0] is not None:
                timer[0].cancel()
                timer[0] = None
        current = state.constraints
        if current is None:
            return
        changes = {
            name: float(h.value)
            for name, h in fields.items()
            if float(h.value) != float(getattr(current, name))
        }
        if changes and not session.set_constraints(**changes):
            show_constraints("constraints", state.constraints)

    def on_field(event: viser.GuiEvent) -> None:
        if event.client is None:  # our own update from the state
            return
        with lock:  # typing sends every keystroke: apply once the value has settled
            if timer[0] is not None:
                timer[0].cancel()
            timer[0] = threading.Timer(SETTLE_S, apply_fields)
            timer[0].daemon = True
            timer[0].start()

    for handle in fields.values():
        handle.on_update(on_field)

    def sync_options() -> None:
        session.options.optimizer = PLANNERS[planner.value]  # type: ignore[assignment]
        session.options.time_budget_s = float(budget.value)
        session.options.whale_motion = WHALE_MODELS[whale_model.value]  # type: ignore[assignment]

    for handle in (planner, budget, whale_model):
        handle.on_update(lambda _e: sync_options())

    @replan.on_click
    def _(_event: viser.GuiEvent) -> None:
        apply_fields()
        sync_options()
        session.replan(reason="gui")

    @cancel.on_click
    def _(_event: viser.GuiEvent) -> None:
        session.cancel_replan()

    def show_status(_topic: str, st: ReplanStatus) -> None:
        running = st.state == "running"
        progress.value = (
            float(min(max(st.progress, 0.0), 1.0) * 100.0)
            if running
            else (100.0 if st.state == "done" else 0.0)
        )
        progress.animated = running
        cancel.disabled = not running
        status.content = status_markdown(st)

    def show_scenario(_topic: str, sc: Any) -> None:
        if sc is not None:
            budget.value = float(sc.optimizer.time_budget_s)
            sync_options()

    state.subscribe("constraints", show_constraints)
    state.subscribe("scenario", show_scenario)
    state.subscribe("replan", show_status)
    show_scenario("scenario", state.scenario)
    sync_options()
    show_status("replan", state.replan)
    return panel
