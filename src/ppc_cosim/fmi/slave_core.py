"""What every slave of the package does, whatever its FMI edition: life cycle, failures, FMU state.

Errors never propagate into the pythonfmu wrapper: pythonfmu 0.7 (FMI 2.0)
turns any Python exception into fmi2Fatal and frees the Python instance,
after which a host's fmi2Terminate/fmi2FreeInstance dereferences a null
object and crashes the process; pythonfmu3 0.3.4 (FMI 3.0) releases the
instance's objects once when it reports the exception and again when the
instance is freed. So a failure (a bad start value at initialisation, a NaN
input, a prescribed-performance violation) is logged as one line with Error
status and doStep returns Discard; every later doStep is refused with the
same message, and the instance can still be terminated and freed.

pythonfmu drops every log message when the host instantiated with
loggingOn = false, and some hosts ignore Discard: so a failure is also
written as one line to stderr, unless the environment variable
``PPC_COSIM_FMU_STDERR`` is ``0`` (ppc-cosim's own engines set it: they
show every logged message themselves).

An edition (:class:`ppc_cosim.fmi.slave.VectorSlave` for FMI 2.0,
:class:`ppc_cosim.fmi3.slave.Fmi3VectorSlave` for FMI 3.0) puts this class
before its pythonfmu base and implements :meth:`SlaveCore.vector` and
:meth:`SlaveCore.scalar`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import PpcCosimError
from . import STDERR_SWITCH

__all__ = ["SlaveCore"]

if TYPE_CHECKING:

    class _PythonfmuSlave:
        """What the core uses of either pythonfmu base (typing only)."""

        instance_name: str
        resources: str | None
        modelName: str | None

        def __init__(self, **kwargs: Any) -> None: ...
        def log(self, msg: str, status: Any = ..., category: str | None = ..., debug: bool = ...) -> None: ...
        def _get_fmu_state(self) -> dict: ...
        def _set_fmu_state(self, state: dict) -> None: ...

else:
    _PythonfmuSlave = object


class SlaveCore(_PythonfmuSlave):
    """Life cycle of a slave: :meth:`setup` when initialisation ends, :meth:`advance` per doStep.

    Subclasses register their variables in ``__init__`` with :meth:`vector`
    and :meth:`scalar`, build their model in :meth:`setup` (called when
    initialisation ends, after the host set start values) and advance it in
    :meth:`advance`. Package errors become Error status with a one-line message.
    """

    author = "ppc-cosim developers"
    license = "MIT"
    error_status: ClassVar[Any]
    """The edition's status for a failure (its pythonfmu enum member: fmi2Error or fmi3Error)."""
    warning_status: ClassVar[Any]

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.ready = False
        self.failed = False
        self.failure = ""
        self.phase = "instantiated"
        self._sizes: dict[str, int] = {}  # vector attribute -> its number of elements
        self._placed: dict[str, tuple[str, int]] = {}  # vector attribute -> (its buffer, offset there)

    # --- variable registration (each edition) --------------------------------------
    def vector(
        self, name: str, kind: str, unit: str, description: str, size: int | None = None
    ) -> None:  # pragma: no cover - each edition
        """Register ``self.<name>`` (a float array) as a vector variable; kind: parameter, input, output."""
        raise NotImplementedError

    def scalar(
        self, name: str, kind: str, unit: str | None, description: str, type_: str = "real"
    ) -> None:  # pragma: no cover - each edition
        """Register the attribute ``self.<name>`` as one scalar variable (real, integer or string)."""
        raise NotImplementedError

    def share_buffer(self, buffer: str, names: Sequence[str]) -> None:
        """Make the registered vectors ``names`` consecutive views of one new flat array ``self.<buffer>``.

        Setting (or getting) their elements in that order is then one slice of the buffer
        (FMI 2.0: one fmi2SetReal). The vectors keep their values, and from then on must only
        be written in place.
        """
        array = np.concatenate([getattr(self, name) for name in names]).astype(float)
        setattr(self, buffer, array)
        self._sizes[buffer] = len(array)
        offset = 0
        for name in names:
            size = self._sizes[name]
            setattr(self, name, array[offset : offset + size])
            self._placed[name] = (buffer, offset)
            offset += size

    # --- the model's hooks ------------------------------------------------------------
    def resource_path(self, name: str) -> Path:
        """A file of the FMU's resources folder (absolute paths pass through)."""
        path = Path(name)
        if path.is_absolute() or self.resources is None:
            return path
        return Path(self.resources) / path

    def setup(self) -> None:  # pragma: no cover - overridden
        """Validate start values and build the model (at exit of initialisation)."""

    def advance(self, t: float, h: float) -> bool:  # pragma: no cover - overridden
        """Advance the model from t to t + h; False means discard."""
        raise NotImplementedError

    def model_state(self) -> dict:
        """The model's internal state beyond the FMI variables (JSON-serialisable)."""
        return {}

    def restore_model_state(self, state: dict) -> None:
        """Restore what :meth:`model_state` returned."""

    def _get_fmu_state(self) -> dict:
        state = super()._get_fmu_state()
        state["__model__"] = self.model_state() if self.ready else None
        state["__ready__"] = self.ready
        state["__phase__"] = self.phase
        return state

    def _set_fmu_state(self, state: dict) -> None:
        state = dict(state)
        model = state.pop("__model__", None)
        self.ready = bool(state.pop("__ready__", self.ready))
        self.phase = str(state.pop("__phase__", self.phase))
        super()._set_fmu_state(state)
        if model is not None:
            self.restore_model_state(model)

    def error(self, message: str) -> None:
        """Log ``message`` with Error status (one line, no traceback)."""
        self.log(message, self.error_status)

    def warning(self, message: str) -> None:
        """Log ``message`` with Warning status."""
        self.log(message, self.warning_status)

    # --- life cycle --------------------------------------------------------------
    def enter_initialization_mode(self) -> None:
        if self.phase != "instantiated":
            self._fail(PpcCosimError(f"enterInitializationMode called in the {self.phase} state"))
            return
        self.phase = "initialising"

    def exit_initialization_mode(self) -> None:
        if self.phase != "initialising":
            self._fail(
                PpcCosimError(
                    f"exitInitializationMode called in the {self.phase} state"
                    " (expected after enterInitializationMode)"
                )
            )
            return
        self.phase = "stepping"
        try:
            self.setup()
        except Exception as exc:  # must not reach pythonfmu (module notes)
            self._fail(exc)
            return
        self.ready = True
        self.failed = False
        self.failure = ""

    def terminate(self) -> None:
        self.phase = "terminated"
        self.ready = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self.ready:
            if self.phase == "terminated":
                self.error(f"{self.instance_name}: doStep called after terminate")
            elif self.failed:
                self.error(f"{self.instance_name}: cannot step after a failure: {self.failure}")
            else:
                self.error(f"{self.instance_name}: doStep called before initialisation completed")
            return False
        try:
            return bool(self.advance(current_time, step_size))
        except Exception as exc:  # must not reach pythonfmu (module notes)
            self._fail(exc)
            return False

    def _fail(self, exc: Exception) -> None:
        """Log a failure as one Error line; the instance stays valid for terminate/free."""
        self.ready = False
        self.failed = True
        if isinstance(exc, PpcCosimError):
            self.failure = str(exc)
        else:
            self.failure = f"internal error {type(exc).__name__}: {exc}"
        line = f"{self.instance_name}: {self.failure}"
        self.error(line)
        if os.environ.get(STDERR_SWITCH, "1") != "0":
            print(f"[{self.modelName}] error: {line}", file=sys.stderr, flush=True)
