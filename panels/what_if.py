"""What-if panel: ETA, speed bounds, planner, time budget and whale model; Replan / Cancel with progress.

ETA (h), speed bounds (kn) and the GA budget (s) are typed as text and read
exactly as typed (:mod:`mute_console.console.what_if_input`): a value that
does not read, or is out of range, is refused with one plain sentence with
units under the fields, and nothing changes. ETA and speed bounds are the
shared state's constraints: a good value is applied once typing has settled
(or at Replan), and a change from elsewhere (another tab, a ROS parameter)
shows here. A line under the fields says what the plan on screen was
planned with, and marks the fields "not applied" while they differ from it.
Replan runs in the background; Cancel stops it at once.

Speed orders: the operational limits of the speed profile (fastest change in
kn per 10 min, minimum time between orders in min, maximum number of orders;
an empty field is no limit), applied at Replan when "Limit speed orders" is
ticked, and dropped when it is not (the paper's free profile). The DP meets
them exactly, the GA by repair.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import viser

from mute_console.console.what_if_input import fmt, read_speed_orders, read_what_if
from mute_console.sim.state import Constraints, ReplanStatus

if TYPE_CHECKING:
    from viser._gui_handles import GuiProgressBarHandle

    from scene.app import ConsoleApp

SETTLE_S = 0.6
"""A typed field is applied this long (s) after its last keystroke (or at Replan)."""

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
LABELS: dict[str, str] = {
    "eta_h": "ETA (h)",
    "speed_min_kn": "Min speed (kn)",
    "speed_max_kn": "Max speed (kn)",
    "time_budget_s": "GA budget (s)",
}


@dataclass
class WhatIfPanel:
    eta: viser.GuiTextHandle
    speed_min: viser.GuiTextHandle
    speed_max: viser.GuiTextHandle
    planner: viser.GuiDropdownHandle[str]
    budget: viser.GuiTextHandle
    whale_model: viser.GuiDropdownHandle[str]
    input_status: viser.GuiMarkdownHandle
    applied: viser.GuiMarkdownHandle
    replan: viser.GuiButtonHandle
    cancel: viser.GuiButtonHandle
    progress: GuiProgressBarHandle
    status: viser.GuiMarkdownHandle
    orders_on: viser.GuiCheckboxHandle | None = None
    orders: dict[str, viser.GuiTextHandle] | None = None


def speed_orders_text(sc: Any) -> str:
    """The scenario's speed-order limits in words."""
    limits = sc.speed_constraints() if sc is not None else None
    return limits.describe() if limits is not None else "free (as the paper)"


def status_markdown(status: ReplanStatus) -> str:
    """One line on the planner's state."""
    if status.state == "idle":
        return f"planner idle{': ' + status.message if status.message else ''}"
    if status.state == "running":
        return f"planning ({status.progress * 100:.0f} %): {status.message}"
    return f"{status.state}: {status.message}"


def input_markdown(problems: str) -> str:
    return f"**⚠ not applied:** {problems}" if problems else ""


def applied_markdown(plan: Any, c: Constraints | None, optimizer: str | None, motion: str | None) -> str:
    """What the plan on screen was planned with; the what-if settings that differ are "not applied"."""
    if plan is None:
        return "*no plan on screen yet*"
    sc = plan.scenario
    shown = {
        "ETA": (f"{plan.optimal.eta_h:g} h", None if c is None else f"{c.eta_h:g} h"),
        "speeds": (
            f"{sc.ship.speed_min_kn:g}-{sc.ship.speed_max_kn:g} kn",
            None if c is None else f"{c.speed_min_kn:g}-{c.speed_max_kn:g} kn",
        ),
        "speed optimiser": (sc.optimizer.speed_optimizer.upper(), optimizer.upper() if optimizer else None),
        "whale model": (sc.whales.motion, motion),
        "speed orders": (speed_orders_text(sc), None),
    }
    text = "plan on screen: " + ", ".join(f"{k} {v[0]}" for k, v in shown.items())
    pending = [f"{k} {v[1]}" for k, v in shown.items() if v[1] is not None and v[1] != v[0]]
    if pending:
        text += f"  \n**not applied** (press Replan): {', '.join(pending)}"
    return text


def install(server: viser.ViserServer, app: ConsoleApp) -> WhatIfPanel:
    session = app.session
    state = session.state
    c = state.constraints or Constraints(12.0, 8.0, 16.0)
    with server.gui.add_folder("What-if"):
        eta = server.gui.add_text(LABELS["eta_h"], fmt(c.eta_h), hint="arrival time after departure (h)")
        speed_min = server.gui.add_text(LABELS["speed_min_kn"], fmt(c.speed_min_kn), hint="knots")
        speed_max = server.gui.add_text(LABELS["speed_max_kn"], fmt(c.speed_max_kn), hint="knots")
        planner = server.gui.add_dropdown("Planner", list(PLANNERS), initial_value="scenario's own")
        budget = server.gui.add_text(
            LABELS["time_budget_s"], "60", hint="speed optimiser time budget (s, GA)"
        )
        whale_model = server.gui.add_dropdown(
            "Whale model", list(WHALE_MODELS), initial_value="scenario's own"
        )
        with server.gui.add_folder("Speed orders"):
            orders_on = server.gui.add_checkbox(
                "Limit speed orders", False, hint="plan a profile the bridge can sail (applied at Replan)"
            )
            orders = {
                "max_change_kn_per_10min": server.gui.add_text(
                    "Rate (kn per 10 min)", "1", hint="fastest speed change; empty: no limit"
                ),
                "min_interval_min": server.gui.add_text(
                    "Min between orders (min)", "30", hint="hold each ordered speed this long; empty: none"
                ),
                "max_orders": server.gui.add_text(
                    "Max orders", "8", hint="speed orders after departure; empty: any"
                ),
            }
        input_status = server.gui.add_markdown("")
        applied = server.gui.add_markdown("")
        replan = server.gui.add_button("Replan", color="green", hint="plan the voyage with these settings")
        cancel = server.gui.add_button("Cancel", color="red", disabled=True, hint="stop the running replan")
        progress = server.gui.add_progress_bar(0.0, animated=False)
        status = server.gui.add_markdown(status_markdown(state.replan))
    panel = WhatIfPanel(
        eta, speed_min, speed_max, planner, budget, whale_model, input_status, applied, replan, cancel,
        progress, status, orders_on, orders,
    )  # fmt: skip

    fields = {"eta_h": eta, "speed_min_kn": speed_min, "speed_max_kn": speed_max}
    texts = {**fields, "time_budget_s": budget}
    lock = threading.Lock()
    timer: list[threading.Timer | None] = [None]
    last_client: list[int | None] = [None]

    def show_applied() -> None:
        optimizer = PLANNERS[planner.value] or (
            state.scenario.optimizer.speed_optimizer if state.scenario is not None else None
        )
        motion = WHALE_MODELS[whale_model.value] or (
            state.scenario.whales.motion if state.scenario is not None else None
        )
        plan = state.plan if session.mode != "replay" else None
        applied.content = applied_markdown(plan, state.constraints, optimizer, motion)

    def show_constraints(_topic: str, new: Any) -> None:
        """A change of the shared constraints: show it, unless the field already reads that value."""
        if new is not None:
            read = read_what_if({k: h.value for k, h in fields.items()})
            for name, handle in fields.items():
                value = float(getattr(new, name))
                if read.values.get(name) != value:
                    handle.value = fmt(value)  # type: ignore[misc]
        show_applied()

    def apply_fields() -> str:
        """Read every field; apply the constraints that changed (together). Why not, if refused."""
        with lock:
            if timer[0] is not None:
                timer[0].cancel()
                timer[0] = None
        read = read_what_if({k: h.value for k, h in texts.items()})
        input_status.content = input_markdown(read.message)
        if not read.ok:
            return read.message
        session.options.time_budget_s = read.values["time_budget_s"]
        current = state.constraints
        if current is None:
            return ""
        changes = {n: v for n, v in read.values.items() if n in fields and v != float(getattr(current, n))}
        if changes and not session.set_constraints(last_client[0], **changes):
            return "the shared state refused the change"
        show_applied()
        return ""

    def on_field(event: viser.GuiEvent) -> None:
        if event.client is None:  # our own update from the state
            return
        last_client[0] = event.client.client_id
        with lock:  # typing sends every keystroke: apply once the value has settled
            if timer[0] is not None:
                timer[0].cancel()
            pending = threading.Timer(SETTLE_S, apply_fields)
            pending.daemon = True
            timer[0] = pending
            pending.start()

    for handle in texts.values():
        handle.on_update(on_field)

    def read_orders() -> str:
        """Put the speed-order settings into the planner options; why not, if they do not read."""
        if not orders_on.value:
            session.options.speed_orders = "off"
            return ""
        values, problems = read_speed_orders({k: h.value for k, h in orders.items()})
        if problems:
            return "; ".join(problems)
        session.options.speed_orders = values
        return ""

    def sync_options() -> None:
        session.options.optimizer = PLANNERS[planner.value]  # type: ignore[assignment]
        session.options.whale_motion = WHALE_MODELS[whale_model.value]  # type: ignore[assignment]
        read = read_what_if({"time_budget_s": budget.value})
        if read.ok:
            session.options.time_budget_s = read.values["time_budget_s"]
        show_applied()

    def on_option(event: viser.GuiEvent) -> None:
        sync_options()
        if event.client is not None:
            session.audit.record(
                event.client.client_id, "what-if", "applied",
                f"planner {planner.value}, whale model {whale_model.value}",
            )  # fmt: skip

    for option in (planner, whale_model):
        option.on_update(on_option)

    @replan.on_click
    def _(event: viser.GuiEvent) -> None:
        client = event.client.client_id if event.client is not None else None
        last_client[0] = client
        problem = apply_fields() or read_orders()
        if problem:
            input_status.content = input_markdown(problem)
            session.audit.record(client, "replan", "refused", problem)
            state.notify("error", f"not replanned: {problem}")
            return
        sync_options()
        session.replan(reason="Replan", client=client)

    @cancel.on_click
    def _(event: viser.GuiEvent) -> None:
        session.cancel_replan(event.client.client_id if event.client is not None else None)

    def show_status(_topic: str, st: ReplanStatus) -> None:
        running = st.state == "running"
        progress.value = (  # type: ignore[misc]
            float(min(max(st.progress, 0.0), 1.0) * 100.0)
            if running
            else (100.0 if st.state == "done" else 0.0)
        )
        progress.animated = running
        cancel.disabled = not running
        status.content = status_markdown(st)

    def show_scenario(_topic: str, sc: Any) -> None:
        if sc is not None:
            budget.value = fmt(float(sc.optimizer.time_budget_s))  # type: ignore[misc]
            limits = sc.speed_constraints()
            orders_on.value = limits is not None  # type: ignore[misc]
            if limits is not None:
                rate = limits.max_change_kn_per_min
                orders["max_change_kn_per_10min"].value = "" if rate is None else fmt(rate * 10)  # type: ignore[misc]
                orders["min_interval_min"].value = (  # type: ignore[misc]
                    fmt(limits.min_interval_min) if limits.min_interval_min else ""
                )
                orders["max_orders"].value = "" if limits.max_orders is None else str(limits.max_orders)  # type: ignore[misc]
            session.options.speed_orders = None  # the scenario's own until Replan reads the fields
            sync_options()

    state.subscribe("constraints", show_constraints)
    state.subscribe("scenario", show_scenario)
    state.subscribe("replan", show_status)
    state.subscribe("plan", lambda _t, _p: show_applied())
    session.on_voyage_changed(lambda _s: show_applied())
    show_scenario("scenario", state.scenario)
    sync_options()
    show_status("replan", state.replan)
    show_constraints("constraints", state.constraints)
    return panel
