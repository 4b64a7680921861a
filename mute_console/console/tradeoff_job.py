"""The ETA trade-off for the console, computed in a background thread (no viser here).

:class:`TradeoffJob` runs :func:`~mute_console.planning.tradeoff.eta_tradeoff`
on the what-if scenario of a :class:`~mute_console.console.session.ConsoleSession`
(exact DP at each ETA of the scenario's ETA +- 2 h, every 30 min by default)
and tells its listeners about progress and the result. It plans under the
process's planning lock (:data:`~mute_console.console.replan.PLANNING`), so
it and a replan never plan at once: it waits for a running replan, and a
replan started meanwhile waits for it. Starting it and planning an ETA of
its curve are operator actions (``trade-off``, ``plan-eta``): the session
refuses a viewer (:class:`~mute_console.console.access.AccessDenied`).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mute_console.console.audit import Client
from mute_console.console.replan import PLANNING, TRADEOFF_HOLDER
from mute_console.errors import MuteError
from mute_console.planning.plan import PlanCancelled
from mute_console.planning.tradeoff import Tradeoff, eta_grid, eta_tradeoff

if TYPE_CHECKING:
    from mute_console.console.session import ConsoleSession
    from mute_console.planning.plan import Plan

log = logging.getLogger(__name__)

HALF_RANGE_H = 2.0
STEP_MIN = 30.0


@dataclass(frozen=True)
class TradeoffStatus:
    state: str
    """``idle``, ``running``, ``done``, ``failed`` or ``cancelled``."""
    progress: float = 0.0
    message: str = ""


class TradeoffJob:
    """One trade-off computation at a time for a console session."""

    def __init__(self, session: ConsoleSession) -> None:
        self.session = session
        self.status = TradeoffStatus("idle")
        self.result: Tradeoff | None = None
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()
        self._reporting = threading.RLock()
        self._listeners: list[Callable[[TradeoffJob], None]] = []

    def on_change(self, callback: Callable[[TradeoffJob], None]) -> None:
        self._listeners.append(callback)

    def _set(self, status: TradeoffStatus) -> None:
        with self._reporting:  # the job thread and a tab's request report: one at a time, in order
            self._report(status)

    def _report(self, status: TradeoffStatus) -> None:
        self.status = status
        for cb in list(self._listeners):
            try:
                cb(self)
            except Exception:
                log.exception("trade-off listener failed")

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(
        self, half_range_h: float = HALF_RANGE_H, step_min: float = STEP_MIN, *, client: Client = None
    ) -> bool:
        """Start computing over the ETA +- ``half_range_h`` (h) every ``step_min`` (min).

        False if one runs already or there is no scenario; AccessDenied if ``client`` is a viewer.
        """
        self.session.authorize(client, "trade-off")
        if self.running:
            return False
        try:
            scenario = self.session.planning_scenario()
        except MuteError as exc:
            self._set(TradeoffStatus("failed", 0.0, str(exc)))
            return False
        own = scenario.voyage.eta_h
        etas = eta_grid(max(0.25, own - half_range_h), own + half_range_h, step_min)
        self._cancel.clear()

        def run() -> None:
            if PLANNING.holder:
                self._set(TradeoffStatus("running", 0.0, f"waiting for {PLANNING.holder} to finish"))
            with PLANNING.queue():
                while not PLANNING.acquire(TRADEOFF_HOLDER, timeout=0.1):
                    if self._cancel.is_set():
                        self._set(TradeoffStatus("cancelled", 0.0, "trade-off cancelled"))
                        return
            try:
                result = eta_tradeoff(
                    scenario, etas, self.session.env, self.session.field,
                    on_progress=lambda f, m: self._set(TradeoffStatus("running", f, m)),
                    cancelled=self._cancel.is_set,
                )  # fmt: skip
            except PlanCancelled:
                self._set(TradeoffStatus("cancelled", 0.0, "trade-off cancelled"))
                return
            except MuteError as exc:
                self._set(TradeoffStatus("failed", 0.0, str(exc)))
                return
            except Exception as exc:  # a bug: say so, keep the console up
                log.exception("trade-off failed")
                self._set(TradeoffStatus("failed", 0.0, f"internal error: {type(exc).__name__}: {exc}"))
                return
            finally:
                PLANNING.release()
            self.result = result
            ok = len(result.feasible())
            self._set(TradeoffStatus("done", 1.0, f"{ok} of {len(result.points)} ETAs feasible"))

        self._set(TradeoffStatus("running", 0.0, f"{len(etas)} ETAs from {etas[0]:g} to {etas[-1]:g} h"))
        self._thread = threading.Thread(target=run, name="mute-tradeoff", daemon=True)
        self._thread.start()
        return True

    def plan_eta(self, eta_h: float, client: Client = None) -> Plan:
        """Show the curve's own plan at ``eta_h`` (h) and make it the ETA; the plan shown.

        AccessDenied if ``client`` is a viewer; MuteError (one line) if there
        is no curve, ``eta_h`` is not one of its feasible ETAs, or the console
        does not show a plan (replay, live).
        """
        self.session.authorize(client, "plan-eta")
        result = self.result
        if result is None:
            raise MuteError("no trade-off curve yet: press Compute trade-off")
        chosen = next((p for e, p in result.plans.items() if abs(e - eta_h) < 1e-9), None)
        if chosen is None:
            raise MuteError(f"ETA {eta_h:g} h is not a feasible point of the curve")
        if self.session.mode != "plan":
            raise MuteError(f"{self.session.mode} mode: a trade-off plan is shown in plan mode only")
        if not self.session.set_constraints(client, eta_h=eta_h):
            raise MuteError(f"ETA {eta_h:g} h was refused by the shared state")
        self.session.state.set_plan(chosen)
        self.session.audit.record(
            client, "trade-off", "planned", f"ETA {eta_h:g} h: J_s {chosen.optimal_exposure.j_s_db:.2f} dB"
        )
        return chosen

    def cancel(self, client: Client = None) -> bool:
        """Stop the running computation (it reports ``cancelled``); False if none runs.

        AccessDenied if ``client`` is a viewer."""
        self.session.authorize(client, "trade-off")
        if not self.running:
            return False
        self._cancel.set()
        self.session.audit.record(client, "trade-off", "cancelled", self.status.message)
        return True

    def wait(self, timeout_s: float | None = None) -> bool:
        t = self._thread
        if t is not None:
            t.join(timeout_s)
        return not self.running
