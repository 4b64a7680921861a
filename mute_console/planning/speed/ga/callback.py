"""What the GA reports after each generation: the progress record, a progress bar, a cancel check."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pymoo.core.callback import Callback

from mute_console.planning.speed.result import GAProgress


class GACallback(Callback):
    """pymoo ``Callback`` of the speed GA, called after every generation.

    Asks ``cancelled()`` first (true: the run stops with reason ``cancelled``, keeping the best
    speeds so far), then appends the generation's :class:`GAProgress` to ``history``, moves the
    tqdm bar (``progress_bar``) and hands the record to ``on_progress``.
    """

    def __init__(
        self,
        on_progress: Callable[[GAProgress], None] | None = None,
        cancelled: Callable[[], bool] | None = None,
        progress_bar: bool = False,
        total: int | None = None,
    ) -> None:
        super().__init__()
        self.on_progress = on_progress
        self.cancelled = cancelled
        self.history: list[GAProgress] = []
        self._bar: Any = None
        if progress_bar:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="GA speeds", unit="gen")

    def notify(self, algorithm: Any) -> None:
        termination = algorithm.termination
        if self.cancelled is not None and not termination.has_terminated() and self.cancelled():
            termination.stop("cancelled")
        p: GAProgress = algorithm.progress()
        self.history.append(p)
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(j_s=f"{p.best_j_s_db:.3f}")
            if p.done:
                self._bar.close()
        if self.on_progress is not None:
            self.on_progress(p)
