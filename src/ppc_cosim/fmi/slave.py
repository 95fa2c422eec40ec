"""The FMI 2.0 edition of the package's pythonfmu slaves: vector variables ``name[i]``, units.

The life cycle, failures and FMU state are the edition-neutral
:class:`ppc_cosim.fmi.slave_core.SlaveCore` (errors never reach pythonfmu:
its notes); this class maps per-joint vectors to scalar FMI 2.0 variables
``name[1..n]`` and back, with a fast path for runs of consecutive elements.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Collection, Sequence
from typing import Any
from xml.etree.ElementTree import Element

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import ScalarVariable

from .model_description import complete_model_description
from .slave_core import SlaveCore

__all__ = ["VectorSlave", "ROBOT_RESOURCE"]

ROBOT_RESOURCE = "robot.urdf"
"""File name of the robot description inside every FMU's resources folder."""

_Plan = tuple[tuple[str, int, int, bool], ...]
"""A transfer plan: runs (vector attribute, first index, last index + 1, whole vector) of consecutive
elements; empty for value references that are not all vector elements."""

_PARAMETER = {"causality": Fmi2Causality.parameter, "variability": Fmi2Variability.fixed}
_INPUT = {"causality": Fmi2Causality.input, "variability": Fmi2Variability.continuous}
_OUTPUT = {"causality": Fmi2Causality.output, "variability": Fmi2Variability.continuous}


class VectorSlave(SlaveCore, Fmi2Slave):
    """pythonfmu slave with per-joint vector variables ``name[i]`` (i from 1); see :class:`SlaveCore`."""

    error_status = Fmi2Status.error
    warning_status = Fmi2Status.warning

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.units: dict[str, str] = {}
        self._slots: dict[int, tuple[str, int]] = {}  # value reference -> (vector attribute, index)
        self._settable: set[int] = set()
        self._get_plans: dict[tuple[int, ...], _Plan] = {}
        self._set_plans: dict[tuple[int, ...], _Plan] = {}
        self._fetchers: dict[tuple[int, ...], Callable[[Sequence[int]], list[float]]] = {}
        self._storers: dict[tuple[int, ...], Callable[[Sequence[int], Sequence[float]], None]] = {}
        # the last call's value references and its fetcher / storer, tried first (see get_real)
        self._get_vrs: list[int] | None = None
        self._get_fetch: Callable[[Sequence[int]], list[float]] = super().get_real
        self._set_vrs: list[int] | None = None
        self._set_store: Callable[[Sequence[int], Sequence[float]], None] = super().set_real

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
        """fmi2GetReal: the values as slices of the vector attributes (same values as the getters).

        pythonfmu passes a new list at every call, and a host's transfer repeats the same value
        references step after step: the last call's fetcher is tried first, at the cost of one
        list comparison (hashing a tuple of them for the cache costs three times that; only a
        list is compared, since an array's == compares element by element).
        """
        if type(vrs) is list and vrs == self._get_vrs:
            return self._get_fetch(vrs)
        key = tuple(vrs)
        fetch = self._fetchers.get(key)
        if fetch is None:
            fetch = self._fetchers[key] = self._fetcher(self._plan(key, self._get_plans, self._slots))
        self._get_vrs, self._get_fetch = list(key), fetch
        return fetch(vrs)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        """fmi2SetReal: writes slices of the vector attributes (same effect as the setters); the
        last call's storer is tried first (as in :meth:`get_real`)."""
        if type(vrs) is list and vrs == self._set_vrs:
            self._set_store(vrs, values)
            return
        key = tuple(vrs)
        store = self._storers.get(key)
        if store is None:
            store = self._storers[key] = self._storer(self._plan(key, self._set_plans, self._settable))
        self._set_vrs, self._set_store = list(key), store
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
