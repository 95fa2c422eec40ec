"""What the master's step loop asks of a slot (the contract an FMI 3.0 slot fills): the calls
bound by _Slot.bind, made with ctypes arguments converted once, in Gauss-Seidel order."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from ppc_cosim.cosim.master import _FailureError, _Slot, _StepError, _steps

H = 0.25


class _FakeLoaded:
    """The part of a LoadedFMU a failing call touches."""

    def __init__(self) -> None:
        self.worst = 0

    def note_status(self, status: int) -> None:
        self.worst = max(self.worst, status)


def _slot(name: str, values: np.ndarray, src: list[int], offset: int, n_read: int, calls: list) -> _Slot:
    """A slot whose 'FMU' doubles its inputs into its outputs and logs every call."""
    slot = object.__new__(_Slot)
    slot.name, slot.loaded, slot.c = name, _FakeLoaded(), 1234
    slot.n_in, slot.src, slot.gather = len(src), np.asarray(src, dtype=np.intp), True
    slot.in_vr = (ctypes.c_uint * max(len(src), 1))(*range(len(src)))
    slot.in_view = np.zeros(len(src))
    slot.in_ptr = slot.in_view.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    slot.n_read, slot.read_vr = n_read, (ctypes.c_uint * n_read)(*range(n_read))
    slot.read_view = values[offset : offset + n_read]
    slot.read_ptr = slot.read_view.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def set_fn(c, vr, n, ptr):
        calls.append((name, "set", c.value, n.value, [ptr[i] for i in range(n.value)]))
        return 0

    def step_fn(c, t, h, flag):
        calls.append((name, "step", t.value, h.value, flag.value))
        return 3 if t.value >= 99.0 else 0

    def get_fn(c, vr, n, ptr):
        for i in range(n.value):
            ptr[i] = 2.0 * (slot.in_view[i] if slot.n_in else 1.0)
        calls.append((name, "get", n.value))
        return 0

    slot.bind(set_fn, step_fn, get_fn, H)
    return slot


def test_gauss_seidel_sets_steps_and_reads_each_slot_in_turn_with_converted_arguments():
    """Slot a (no inputs) then b (a's output): b sees a's value of the same sweep; times t0 + k h."""
    values, calls = np.zeros(2), []
    a, b = _slot("a", values, [], 0, 1, calls), _slot("b", values, [0], 1, 1, calls)
    record = np.zeros((3, 2))
    _steps([[a], [b]], values, record, np.arange(2), 1.0, H, 0, 2)
    assert calls[:4] == [
        ("a", "step", 1.0, H, 1),
        ("a", "get", 1),
        ("b", "set", 1234, 1, [2.0]),
        ("b", "step", 1.0, H, 1),
    ]
    assert [c[2] for c in calls if c[1] == "step"] == [1.0, 1.0, 1.25, 1.25]
    np.testing.assert_array_equal(record[1:], [[2.0, 4.0], [2.0, 4.0]])


def test_a_failing_step_names_the_call_the_slot_gives_and_the_step():
    """A doStep returning fmi2Error stops the loop at its step with the slot's STEP_CALL name."""
    values, calls = np.zeros(1), []
    a = _slot("a", values, [], 0, 1, calls)
    with pytest.raises(_StepError) as raised:
        _steps([[a]], values, np.zeros((3, 1)), np.arange(1), 99.0, H, 0, 2)
    failure = raised.value.failure
    assert isinstance(failure, _FailureError)
    assert (raised.value.k, failure.call, failure.status, failure.t) == (0, "fmi2DoStep", 3, 99.0)
    assert a.loaded.worst == 3


def test_a_recording_in_another_order_takes_the_recorded_indices():
    """With columns recorded in another order than the values (not a plain copy), each row holds the
    values at the recorded indices: b's output (twice a's) first, then a's."""
    values, calls = np.zeros(2), []
    a, b = _slot("a", values, [], 0, 1, calls), _slot("b", values, [0], 1, 1, calls)
    record = np.zeros((3, 2))
    _steps([[a], [b]], values, record, np.array([1, 0]), 1.0, H, 0, 2)
    np.testing.assert_array_equal(record[1:], [[4.0, 2.0], [4.0, 2.0]])
