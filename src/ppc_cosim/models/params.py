"""Fields and validation helpers of the frozen parameter dataclasses.

:func:`parameter` makes a field that carries the unit and text the FMUs
publish for it. Each validation helper raises
:class:`~ppc_cosim.errors.ParameterError` naming the field, the value and the
allowed range, so that a wrong start value reaches the user as one line.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import MISSING, Field, field
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = [
    "parameter",
    "field_default",
    "finite",
    "positive",
    "in_open_interval",
    "vector",
    "positive_int",
    "all_finite",
]


def parameter(
    default: Any,
    unit: str | None,
    doc: str,
    per_joint: bool = False,
    joint_default: Callable[[int], Sequence[float]] | None = None,
) -> Any:
    """A dataclass field of a model's parameters, with the unit and text the FMUs publish.

    ``unit`` is a key of the FMUs' BASE_UNITS (the gains with fractional SI
    exponents have named units there, such as "1/s1.5"), None for an integer
    or string field. ``per_joint`` fields take one value per joint (a scalar
    is broadcast); ``joint_default(n)`` gives such a field's default values
    for an n-joint robot when they depend on n (then ``default`` is None).
    """
    metadata: dict[str, Any] = {"unit": unit, "doc": doc, "per_joint": per_joint}
    if joint_default is not None:
        metadata["joint_default"] = joint_default
    return field(default=default, metadata=metadata)


def field_default(item: Field) -> Any:
    """The default value of a dataclass field."""
    if item.default is not MISSING:
        return item.default
    if item.default_factory is not MISSING:
        return item.default_factory()
    raise TypeError(f"parameter field {item.name} has no default")


def finite(field: str, value: object) -> float:
    """``value`` as a finite float."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(field, value, "a real number") from None
    if not math.isfinite(number):
        raise ParameterError(field, value, "a finite real number")
    return number


def all_finite(values: Sequence[float]) -> bool:
    """True if no float of ``values`` is NaN or infinite.

    A NaN or an infinity makes the sum non-finite, and a non-finite sum of finite floats (an
    overflow) is told apart element by element; for the few values of one step this costs a
    fraction of ``np.isfinite(array).all()``.
    """
    return math.isfinite(sum(values)) or all(map(math.isfinite, values))


def positive(field: str, value: object) -> float:
    """``value`` as a float > 0."""
    number = finite(field, value)
    if number <= 0.0:
        raise ParameterError(field, value, "a number > 0")
    return number


def in_open_interval(field: str, value: object, low: float, high: float) -> float:
    """``value`` as a float in the open interval (low, high)."""
    number = finite(field, value)
    if not low < number < high:
        raise ParameterError(field, value, f"a number in the open interval ({low:g}, {high:g})")
    return number


def positive_int(field: str, value: object) -> int:
    """``value`` as an int >= 1 (bools and non-integral floats rejected)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer | float):
        raise ParameterError(field, value, "an integer >= 1")
    if isinstance(value, float) and not value.is_integer():
        raise ParameterError(field, value, "an integer >= 1")
    if int(value) < 1:
        raise ParameterError(field, value, "an integer >= 1")
    return int(value)


def vector(
    field: str,
    value: float | Sequence[float] | np.ndarray,
    n: int,
    *,
    minimum: float | None = None,
    strict: bool = False,
) -> np.ndarray:
    """``value`` as a finite float vector of length n (a scalar is broadcast).

    With ``minimum``, every element must be >= minimum (> minimum if ``strict``).
    """
    try:
        array = np.array(value, dtype=float)  # a copy: the caller's array stays writable
    except (TypeError, ValueError):
        raise ParameterError(field, value, f"a number or a sequence of {n} numbers") from None
    if array.ndim == 0:
        array = np.full(n, float(array))
    if array.shape != (n,):
        raise ParameterError(field, value, f"a number or a sequence of {n} numbers (one per joint)")
    if not np.all(np.isfinite(array)):
        raise ParameterError(field, value, "finite numbers")
    if minimum is not None:
        bad = array <= minimum if strict else array < minimum
        if np.any(bad):
            relation = ">" if strict else ">="
            raise ParameterError(field, value, f"every element {relation} {minimum:g}")
    array.setflags(write=False)
    return array
