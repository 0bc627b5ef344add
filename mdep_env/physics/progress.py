"""Progress of a long launch, reported while the kernel runs, without touching its steps.

The integrator (:func:`mdep_env.physics.kernel.advance`) runs with the GIL released
(``nogil=True``) and returns to Python only when it is done or an array is full. Splitting a
launch into chunks of sail time to report between them would make every chunk boundary a
solver node, which changes the trajectory at the solver's tolerance. Instead a watcher thread
wakes every ``every_s`` seconds of wall time and hands the callback a snapshot of the node
counters the kernel keeps in its state arrays (sail time, live components, steps): the launch
is integrated exactly as without it, and a run shorter than ``every_s`` calls nothing.
Nothing here prints: the caller's callback decides what to do with a report.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Progress", "ProgressWatcher"]


@dataclass(frozen=True)
class Progress:
    """A snapshot of a launch in progress.

    Attributes
    ----------
    t_s : sail time reached, s (of the newest node, read while the kernel runs).
    t_final_s : sail time the integration is heading for, s.
    components_alive : light components alive at that node.
    steps : accepted solver steps so far (since the last reset).
    elapsed_s : wall time since this integration call started, s.
    """

    t_s: float
    t_final_s: float
    components_alive: int
    steps: int
    elapsed_s: float

    @property
    def fraction(self) -> float:
        """Share of the sail time done, in [0, 1]."""
        return min(1.0, max(0.0, self.t_s / self.t_final_s)) if self.t_final_s > 0 else 1.0


class ProgressWatcher:
    """Call ``callback(read())`` every ``every_s`` seconds of wall time until :meth:`stop`.

    Parameters
    ----------
    read : returns the present :class:`Progress` (called from the watcher thread; it must only read).
    callback : receives each report, in the watcher thread. If it raises, reporting stops and the
        exception is kept in :attr:`error` (the integration is not disturbed).
    every_s : wall time between reports, s (> 0).
    """

    def __init__(self, read: Callable[[], Progress], callback: Callable[[Progress], None], every_s: float) -> None:
        if not every_s > 0.0:
            raise ValueError(f"progress_every_s = {every_s!r} is out of range; allowed (0, inf) s")
        self._read = read
        self._callback = callback
        self._every_s = float(every_s)
        self._stop = threading.Event()
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._loop, name="mdep-progress", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(self._every_s):
            try:
                self._callback(self._read())
            except BaseException as exc:  # noqa: BLE001 - kept for the caller, never kills the run
                self.error = exc
                return

    def stop(self) -> None:
        """End the reports (waits for a report in progress to finish)."""
        self._stop.set()
        self._thread.join()
