"""Ctrl-C (SIGINT) and SIGTERM while runs go: one process-wide state and one signal handler.

* During a run (:func:`run_signals`, around an engine's step loop), the first Ctrl-C or any SIGTERM
  asks the run to stop (``STATE.stop``): the engine ends it as ``interrupted`` at its next chunk. A
  second Ctrl-C ends it at once (``STATE.abort``): KeyboardInterrupt is raised where the process is;
  if that is inside an FMU, its fmi2Fatal is the interrupt's doing and the engine records the run as
  ``interrupted``, not ``failed``.
* Between runs of a command (:func:`command_signals`), Ctrl-C and SIGTERM raise KeyboardInterrupt:
  the command writes its summary with ``interrupted`` rows and exits 130.
* In a worker process of a pool (:func:`init_worker`), a signal between runs only sets
  ``STATE.stop``: the worker starts no further run (``runner.run_one`` returns it as not started).

The handler is installed only in the main thread; elsewhere the state is never set by a signal.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

__all__ = ["STATE", "InterruptState", "command_signals", "init_worker", "run_signals", "stop_requested"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class InterruptState:
    """What the signals asked for: ``stop`` (end the run at its next chunk, start no other), ``abort``
    (a second Ctrl-C: at once); ``in_run`` while an engine steps, ``worker`` in a pool worker."""

    def __init__(self) -> None:
        self.stop = False
        self.abort = False
        self.in_run = False
        self.worker = False
        self.depth = 0  # nesting of command_signals / run_signals that installed the handler

    def clear(self) -> None:
        """Forget earlier requests (a new command, or a run outside any command)."""
        self.stop = self.abort = False


STATE = InterruptState()


def stop_requested() -> bool:
    """True once a signal asked this command (or this pool worker) to stop; always False outside one."""
    return STATE.stop and (STATE.worker or STATE.depth > 0)


def _handler(signum: int, frame: FrameType | None) -> None:
    second = STATE.stop and signum == signal.SIGINT
    STATE.stop = True
    if STATE.in_run:
        if second:
            STATE.abort = True
            raise KeyboardInterrupt
        return
    if not STATE.worker:
        raise KeyboardInterrupt


@contextlib.contextmanager
def _installed() -> Iterator[None]:
    """The handler on SIGINT and SIGTERM for the block (main thread only; nested blocks share it)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[int, Any] = {}
    if STATE.depth == 0:
        previous = {sig: signal.signal(sig, _handler) for sig in _SIGNALS}
    STATE.depth += 1
    try:
        yield
    finally:
        STATE.depth -= 1
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def command_signals() -> Iterator[InterruptState]:
    """Ctrl-C and SIGTERM handled for a command that runs several runs (see the module's text)."""
    if STATE.depth == 0 and not STATE.worker:
        STATE.clear()
    with _installed():
        yield STATE


@contextlib.contextmanager
def run_signals() -> Iterator[InterruptState]:
    """The state an engine checks at every chunk (``STATE.stop``) while its step loop runs."""
    if STATE.depth == 0 and not STATE.worker:
        STATE.clear()  # a run on its own: earlier requests were for earlier runs
    with _installed():
        STATE.in_run = True
        try:
            yield STATE
        finally:
            STATE.in_run = False


def init_worker() -> None:
    """Initialiser of a pool worker process: signals only set ``STATE.stop`` between runs."""
    STATE.worker = True
    STATE.clear()
    for sig in _SIGNALS:
        signal.signal(sig, _handler)
    STATE.depth = 1  # installed for the process's life
