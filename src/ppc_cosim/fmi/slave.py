"""Base class of the package's pythonfmu slaves: vector variables, units, errors.

Errors never propagate into pythonfmu: pythonfmu 0.7 turns any Python
exception into fmi2Fatal and frees the Python instance, after which a host's
fmi2Terminate/fmi2FreeInstance dereferences a null object and crashes the
process. So a failure (a bad start value at initialisation, a NaN input, a
prescribed-performance violation) is logged as one line with fmi2Error
status and doStep returns fmi2Discard; every later doStep is refused with the
same message, and the instance can still be terminated and freed.

pythonfmu drops every log message when the host instantiated with
loggingOn = false, and some hosts ignore fmi2Discard: so a failure is also
written as one line to stderr, unless the environment variable
``PPC_COSIM_FMU_STDERR`` is ``0`` (ppc-cosim's own engines set it: they
show every logged message themselves).
"""

from __future__ import annotations

import operator
import os
import sys
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import ScalarVariable

from ..errors import PpcCosimError
from . import STDERR_SWITCH
from .model_description import complete_model_description

__all__ = ["VectorSlave", "ROBOT_RESOURCE"]

ROBOT_RESOURCE = "robot.urdf"
"""File name of the robot description inside every FMU's resources folder."""

_Plan = tuple[tuple[str, int, int, bool], ...]
"""A transfer plan: runs (vector attribute, first index, last index + 1, whole vector) of consecutive
elements; empty for value references that are not all vector elements."""

_PARAMETER = {"causality": Fmi2Causality.parameter, "variability": Fmi2Variability.fixed}
_INPUT = {"causality": Fmi2Causality.input, "variability": Fmi2Variability.continuous}
_OUTPUT = {"causality": Fmi2Causality.output, "variability": Fmi2Variability.continuous}


class VectorSlave(Fmi2Slave):
    """pythonfmu slave with per-joint vector variables ``name[i]`` (i from 1).

    Subclasses register their variables in ``__init__`` with :meth:`vector`
    and :meth:`scalar`, build their model in :meth:`setup` (called when
    initialisation ends, after the host set start values) and advance it in
    :meth:`advance`. Package errors become fmi2Error with a one-line message.
    """

    author = "ppc-cosim developers"
    license = "MIT"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.units: dict[str, str] = {}
        self.ready = False
        self.failed = False
        self.failure = ""
        self.phase = "instantiated"
        self._slots: dict[int, tuple[str, int]] = {}  # value reference -> (vector attribute, index)
        self._settable: set[int] = set()
        self._sizes: dict[str, int] = {}  # vector attribute -> its number of elements
        self._placed: dict[str, tuple[str, int]] = {}  # vector attribute -> (its buffer, offset there)
        self._get_plans: dict[tuple[int, ...], _Plan] = {}
        self._set_plans: dict[tuple[int, ...], _Plan] = {}
        self._fetchers: dict[tuple[int, ...], Callable[[Sequence[int]], list[float]]] = {}
        self._storers: dict[tuple[int, ...], Callable[[Sequence[int], Sequence[float]], None]] = {}

    # --- variable registration -------------------------------------------------
    def _register(self, var: ScalarVariable, unit: str | None) -> None:
        self.register_variable(var)
        if unit:
            self.units[var.name] = unit

    def vector(
        self,
        name: str,
        kind: str,
        unit: str,
        description: str,
        size: int | None = None,
    ) -> None:
        """Register ``self.<name>`` (a float array) as scalars name[1..size].

        ``kind`` is "parameter", "input" or "output".
        """
        attrs = {"parameter": _PARAMETER, "input": _INPUT, "output": _OUTPUT}[kind]
        size = len(getattr(self, name)) if size is None else size
        self._sizes[name] = size
        for i in range(size):
            getter = lambda i=i: float(getattr(self, name)[i])  # noqa: E731
            setter = None if kind == "output" else (lambda v, i=i: self._set_item(name, i, v))
            initial = Fmi2Initial.exact if kind != "output" else None
            var = Real(
                f"{name}[{i + 1}]",
                getter=getter,
                setter=setter,
                initial=initial,
                description=f"{description} [{i + 1}]" if size > 1 else description,
                **attrs,
            )
            self._register(var, unit)
            self._slots[var.value_reference] = (name, i)
            if setter is not None:
                self._settable.add(var.value_reference)

    def scalar(self, name: str, kind: str, unit: str | None, description: str, type_: str = "real") -> None:
        """Register the attribute ``self.<name>`` as one scalar variable."""
        attrs = {"parameter": _PARAMETER, "input": _INPUT, "output": _OUTPUT}[kind]
        cls = {"real": Real, "integer": Integer, "string": String}[type_]
        extra = {"initial": Fmi2Initial.exact} if kind != "output" else {}
        if type_ != "real":
            attrs = {
                **attrs,
                "variability": Fmi2Variability.fixed if kind == "parameter" else Fmi2Variability.discrete,
            }
        var = cls(name, description=description, **attrs, **extra)
        self._register(var, unit)

    def share_buffer(self, buffer: str, names: Sequence[str]) -> None:
        """Make the registered vectors ``names`` consecutive views of one new flat array ``self.<buffer>``.

        fmi2SetReal (or fmi2GetReal) of their elements in that order is then one slice of the
        buffer. The vectors keep their values, and from then on must only be written in place.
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

    def _set_item(self, name: str, index: int, value: float) -> None:
        array = getattr(self, name)
        array[index] = value

    # --- fast transfer of vector variables (pythonfmu calls these once per fmi2Get/SetReal)
    def _plan(
        self, vrs: Sequence[int], cache: dict[tuple[int, ...], _Plan], allowed: Collection[int]
    ) -> _Plan:
        """``vrs`` as runs of consecutive elements of vector attributes, cached by ``vrs``.

        Each run is (attribute, first index, last index + 1, whether it is the whole vector).
        Empty if a value reference is not an element of a vector variable in ``allowed`` (then
        pythonfmu's per-variable path handles it, errors included).
        """
        key = tuple(vrs)
        plan = cache.get(key)
        if plan is None:
            plan = cache[key] = self._runs(key, allowed)
        return plan

    def _runs(self, vrs: tuple[int, ...], allowed: Collection[int]) -> _Plan:
        runs: list[tuple[str, int, int]] = []
        for vr in vrs:
            if vr not in allowed:
                return ()
            name, index = self._slots[vr]
            if name in self._placed:
                name, offset = self._placed[name]
                index += offset
            if runs and runs[-1][0] == name and runs[-1][2] == index:
                runs[-1] = (name, runs[-1][1], index + 1)
            else:
                runs.append((name, index, index + 1))
        return tuple(
            (name, start, stop, start == 0 and stop == self._sizes[name]) for name, start, stop in runs
        )

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """fmi2GetReal: the values as slices of the vector attributes (same values as the getters)."""
        key = tuple(vrs)
        fetch = self._fetchers.get(key)
        if fetch is None:
            fetch = self._fetchers[key] = self._fetcher(self._plan(key, self._get_plans, self._slots))
        return fetch(vrs)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        """fmi2SetReal: writes slices of the vector attributes (same effect as the setters)."""
        key = tuple(vrs)
        store = self._storers.get(key)
        if store is None:
            store = self._storers[key] = self._storer(self._plan(key, self._set_plans, self._settable))
        store(vrs, values)

    def _fetcher(self, plan: _Plan) -> Callable[[Sequence[int]], list[float]]:
        """fmi2GetReal of one cached plan (pythonfmu's per-variable path if empty); the attributes are
        looked up at each call (the slaves rebind their outputs)."""
        if not plan:
            return super().get_real
        if len(plan) == 1 and plan[0][3]:
            name = plan[0][0]
            return lambda vrs: getattr(self, name).tolist()
        if all(whole for *_, whole in plan):
            arrays = operator.attrgetter(*(name for name, *_ in plan))

            def wholes(vrs: Sequence[int]) -> list[float]:
                values: list[float] = []
                for array in arrays(self):
                    values += array.tolist()
                return values

            return wholes

        def runs(vrs: Sequence[int]) -> list[float]:
            values: list[float] = []
            for name, start, stop, whole in plan:
                array = getattr(self, name)
                values += array.tolist() if whole else array[start:stop].tolist()
            return values

        return runs

    def _storer(self, plan: _Plan) -> Callable[[Sequence[int], Sequence[float]], None]:
        """fmi2SetReal of one cached plan (pythonfmu's per-variable path if empty); writes in place."""
        if not plan:
            return super().set_real
        if len(plan) == 1 and plan[0][3]:
            name = plan[0][0]

            def whole(vrs: Sequence[int], values: Sequence[float]) -> None:
                getattr(self, name)[:] = values

            return whole

        def runs(vrs: Sequence[int], values: Sequence[float]) -> None:
            offset = 0
            for name, start, stop, _ in plan:
                end = offset + stop - start
                getattr(self, name)[start:stop] = values[offset:end]
                offset = end

        return runs

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        """pythonfmu's model description plus units and a complete ModelStructure."""
        root = super().to_xml(model_options or {})
        return complete_model_description(root, self.units)

    # --- life cycle --------------------------------------------------------------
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
        """Log ``message`` with fmi2Error status (one line, no traceback)."""
        self.log(message, Fmi2Status.error)

    def warning(self, message: str) -> None:
        """Log ``message`` with fmi2Warning status."""
        self.log(message, Fmi2Status.warning)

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
        """Log a failure as one fmi2Error line; the instance stays valid for terminate/free."""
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
