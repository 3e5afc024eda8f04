"""Progress that a person can follow: a bar with an ETA on a terminal, plain lines in logs.

:class:`Progress` counts steps of a long stage (annealing moves, pattern-search
evaluations, NSGA-II generations, identification evaluations). On a terminal
(stderr is a TTY and ``GEARWALK_PROGRESS`` is not ``0``) it redraws one line
``label [#####.....] 45 % 12/27, ETA 0:14``; every tenth of the way it logs a
plain line (``label: 45 % (12/27), 6.1 s, ETA 14 s``) to the package's logger,
which the rule's log file receives.
"""

from __future__ import annotations

import logging
import os
import sys
import time

__all__ = ["Progress"]

log = logging.getLogger("gearwalk.core.progress")


def _fmt(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 60}:{seconds % 60:02d}"


class Progress:
    """Progress of ``total`` steps of ``label``.

    Parameters
    ----------
    total : int
        Steps expected (a budget may end a stage early: :meth:`close` finishes it).
    label : str
    width : int
        Bar width in characters.
    """

    def __init__(self, total: int, label: str, width: int = 30):
        self.total = max(int(total), 1)
        self.label = label
        self.width = width
        self.done = 0
        self.t0 = time.perf_counter()
        self.next_log = 0.1
        self.tty = sys.stderr.isatty() and os.environ.get("GEARWALK_PROGRESS", "1") != "0"

    def eta(self) -> float:
        el = time.perf_counter() - self.t0
        return el / self.done * (self.total - self.done) if self.done else float("nan")

    def update(self, done: int | None = None, step: int = 1) -> None:
        """Set the steps done (or advance by ``step``) and report."""
        self.done = min(self.total, self.done + step if done is None else int(done))
        frac = self.done / self.total
        el = time.perf_counter() - self.t0
        if self.tty:
            n = int(round(frac * self.width))
            sys.stderr.write(f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] "
                             f"{100 * frac:3.0f} % {self.done}/{self.total}, ETA "
                             f"{_fmt(self.eta()) if self.done else '?'}  ")
            sys.stderr.flush()
        if frac + 1e-12 >= self.next_log:
            self.next_log = (int(frac * 10) + 1) / 10
            if self.tty:
                sys.stderr.write("\n")  # the log line below the bar; it is redrawn next time
            log.info("%s: %.0f %% (%d/%d), %.1f s, ETA %.0f s", self.label, 100 * frac,
                     self.done, self.total, el, self.eta() if self.done < self.total else 0.0)

    def close(self) -> None:
        """Finish the bar (the stage may end before its budget)."""
        if self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()
        log.info("%s: done, %d steps in %.1f s", self.label, self.done,
                 time.perf_counter() - self.t0)
