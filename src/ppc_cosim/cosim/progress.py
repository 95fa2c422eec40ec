"""A small progress bar on stderr for a sequence of runs (no dependency).

On a terminal it redraws one line (at most 10 times a second); elsewhere
(a log file, CI) it prints one line per finished run.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["RunProgress"]


class RunProgress:
    """``[2/4] SMC  [########------------]  40%  3.1 s``: runs done and the current run's steps."""

    def __init__(
        self, total_runs: int, label: str = "", stream: TextIO | None = None, width: int = 24
    ) -> None:
        self.total = total_runs
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.index = 0
        self.name = ""
        self.started = 0.0
        self._last = 0.0

    def start(self, name: str) -> None:
        """A new run begins."""
        self.index += 1
        self.name = name
        self.started = time.perf_counter()
        self._last = 0.0
        self.update(0, 1)

    def update(self, done: int, total: int) -> None:
        """Steps done of total in the current run (the master's progress callback)."""
        if not self.tty:
            return
        now = time.perf_counter()
        if done < total and now - self._last < 0.1:
            return
        self._last = now
        fraction = done / total if total else 1.0
        filled = round(self.width * fraction)
        bar = "#" * filled + "-" * (self.width - filled)
        prefix = f"{self.label} " if self.label else ""
        elapsed = now - self.started
        line = f"{prefix}[{self.index}/{self.total}] {self.name:<10} [{bar}] {fraction:4.0%} {elapsed:6.1f} s"
        self.stream.write("\r" + line + "\033[K")
        self.stream.flush()

    def finish(self, status: str, wall_time: float) -> None:
        """The current run ended with ``status`` after ``wall_time`` s."""
        prefix = f"{self.label} " if self.label else ""
        line = f"{prefix}[{self.index}/{self.total}] {self.name:<10} {status} in {wall_time:.1f} s"
        self.stream.write(("\r" + line + "\033[K\n") if self.tty else line + "\n")
        self.stream.flush()
