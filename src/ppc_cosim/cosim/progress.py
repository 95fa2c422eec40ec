"""Progress lines on stderr (no dependency): :class:`RunProgress` for a sequence of runs,
:class:`SweepProgress` for a sweep.

On a terminal a bar redraws one line; elsewhere (a log file, CI) each prints
one line per finished run.
"""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO

__all__ = ["RunProgress", "SweepProgress"]


class _Bar:
    """A ``[#####-----]`` bar ``width`` characters wide on ``stream`` (default stderr)."""

    def __init__(self, total: int, label: str, stream: TextIO | None, width: int) -> None:
        self.total = total
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def bar(self, fraction: float) -> str:
        """The bar filled to ``fraction`` (0..1)."""
        filled = round(self.width * fraction)
        return "#" * filled + "-" * (self.width - filled)

    def redraw(self, line: str) -> None:
        """Replace the terminal's current line with ``line``."""
        self.stream.write("\r" + line + "\033[K")
        self.stream.flush()


class RunProgress(_Bar):
    """``[2/4] SMC  [########------------]  40%  3.1 s``: runs done and the current run's steps.

    On a terminal it redraws at most 10 times a second.
    """

    def __init__(
        self, total_runs: int, label: str = "", stream: TextIO | None = None, width: int = 24
    ) -> None:
        super().__init__(total_runs, label, stream, width)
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
        prefix = f"{self.label} " if self.label else ""
        elapsed = now - self.started
        bar = self.bar(fraction)
        self.redraw(
            f"{prefix}[{self.index}/{self.total}] {self.name:<10} [{bar}] {fraction:4.0%} {elapsed:6.1f} s"
        )

    def finish(self, status: str, wall_time: float) -> None:
        """The current run ended with ``status`` after ``wall_time`` s (NaN: it did not run)."""
        prefix = f"{self.label} " if self.label else ""
        took = f" in {wall_time:.1f} s" if not math.isnan(wall_time) else ""
        line = f"{prefix}[{self.index}/{self.total}] {self.name:<10} {status}{took}"
        self.stream.write(("\r" + line + "\033[K\n") if self.tty else line + "\n")
        self.stream.flush()


class SweepProgress(_Bar):
    """``sweep [#####-------] 23/64 runs  1 failed  72 s, ~130 s left`` on a terminal (redrawn);
    elsewhere one line per finished run."""

    def __init__(self, total: int, label: str = "sweep", stream: TextIO | None = None, width: int = 24):
        super().__init__(total, label, stream, width)
        self.done = 0
        self.failed = 0
        self.started = time.perf_counter()
        if self.tty:
            self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self.started
        fraction = self.done / self.total if self.total else 1.0
        left = f", ~{elapsed / self.done * (self.total - self.done):.0f} s left" if self.done else ""
        failed = f"  {self.failed} failed" if self.failed else ""
        bar = self.bar(fraction)
        self.redraw(f"{self.label} [{bar}] {self.done}/{self.total} runs{failed}  {elapsed:.0f} s{left}")

    def finished(self, name: str, status: str, wall_time: float, message: str = "") -> None:
        """Run ``name`` ended with ``status`` after ``wall_time`` s of simulation."""
        self.done += 1
        self.failed += status != "ok"
        wall = "" if math.isnan(wall_time) else f" in {wall_time:.1f} s"
        line = f"[{self.done}/{self.total}] {name} {status}{wall}"
        if self.tty:
            if status != "ok":
                self.stream.write("\r" + f"{line}: {message}" + "\033[K\n")
            self._draw()
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + (f": {message}" if status != "ok" and message else "") + "\n")
        self.stream.flush()
