"""The FMUs' log messages: one logger callback per FMI edition for the whole process, routed to each
instance's :class:`~ppc_cosim.cosim.fmu_loader.LoadedFMU` by the environment pointer the instance
was given (FMI 2.0's componentEnvironment, FMI 3.0's instanceEnvironment)."""

from __future__ import annotations

import ctypes
import itertools
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fmpy.fmi2 import fmi2CallbackFunctions

    from .fmu_loader import LoadedFMU

__all__ = [
    "STATUS_LABELS",
    "LogRecord",
    "fmi2_callbacks",
    "fmi3_logger",
    "forget",
    "pin_logger",
    "status_label",
]

STATUS_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
"""fmi2Status (and fmi3Status) values 0..5 as text."""


def status_label(status: int) -> str:
    """'ERROR' for 3, and so on; the number for an illegal status."""
    return STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else f"status {status}"


@dataclass(frozen=True)
class LogRecord:
    """One message an FMU sent to the logger callback."""

    instance: str
    status: int
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{self.instance}] {status_label(self.status)}: {self.message}"


_SINKS: dict[int, LoadedFMU] = {}
_NEXT_ID = itertools.count(1)
_LOGGER = None
_LOGGER3 = None


def _dispatch(
    env: int | None, instance: bytes | None, status: int, category: bytes | None, message: bytes | None
) -> None:
    """The one logger callback: routes a message to its LoadedFMU by componentEnvironment.

    fmpy's native logger proxy (which formats the printf-style message) keeps
    a single Python logger for the whole process, the last one registered, so
    a callback per instance would receive every instance's messages; the
    componentEnvironment pointer it forwards tells them apart.
    """
    text = (message or b"").decode("utf-8", "replace").strip()
    cat = (category or b"").decode("utf-8", "replace")
    sink = _SINKS.get(int(env or 0))
    if sink is not None:
        sink._on_message(int(status), cat, text)
    elif status >= 1:  # an FMU instantiated elsewhere with fmpy's proxy: show it like fmpy does
        name = (instance or b"").decode("utf-8", "replace")
        print(str(LogRecord(name, int(status), cat, text)), file=sys.stderr, flush=True)


_PINNED = None


def pin_logger() -> None:
    """Make fmpy's native logger proxy call this module's logger again.

    The proxy keeps one logger for the whole process, the one registered
    last. fmpy's own ``FMU2Slave.instantiate()`` and ``simulate_fmu``
    register a logger that dies with their FMU object, after which any FMU's
    message would call freed memory and corrupt the process. Call this after
    using those fmpy APIs; :func:`~.fmu_loader.open_fmu` does it for every instance.
    """
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    global _LOGGER, _PINNED
    if _LOGGER is None:
        _LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
    _PINNED = fmi2CallbackFunctions()
    _PINNED.logger = _LOGGER
    try:
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(_PINNED))
    except Exception:  # pragma: no cover - the proxy library is part of fmpy's wheel
        pass


def fmi2_callbacks(sink: LoadedFMU) -> tuple[int, fmi2CallbackFunctions]:
    """fmi2CallbackFunctions for one instance: the shared logger, and a componentEnvironment naming it."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    global _LOGGER
    if _LOGGER is None:
        _LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
    key = next(_NEXT_ID)
    _SINKS[key] = sink
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = ctypes.c_void_p(key)
    try:  # formats printf-style messages natively (the variadic part ctypes cannot pass)
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(callbacks))
    except Exception:  # pragma: no cover - the proxy library is part of fmpy's wheel
        pass
    return key, callbacks


def forget(key: int) -> None:
    """The instance registered as ``key`` gets no more messages (it is freed)."""
    _SINKS.pop(key, None)


def _dispatch3(env: int | None, status: int, category: bytes | None, message: bytes | None) -> None:
    """The one fmi3LogMessageCallback: routes a message by instanceEnvironment, like :func:`_dispatch`
    (FMI 3.0 passes a formatted message and no instance name)."""
    _dispatch(env, None, status, category, message)


def fmi3_logger() -> Any:
    """The process's fmi3LogMessageCallback (kept alive here: the FMUs hold its address)."""
    from fmpy.fmi3 import fmi3LogMessageCallback

    global _LOGGER3
    if _LOGGER3 is None:
        _LOGGER3 = fmi3LogMessageCallback(_dispatch3)
    return _LOGGER3
