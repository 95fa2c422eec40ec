"""Which library object the master's step loop calls: the FMU's own CDLL, or for a pythonfmu binary the
same library as a ctypes.PyDLL (calls that keep the GIL)."""

from __future__ import annotations

import ctypes
from types import SimpleNamespace

from ppc_cosim.cosim.master import _loop_library, _raw


def _loaded(runs_python: bool) -> SimpleNamespace:
    """The part of a LoadedFMU _loop_library reads, over this process's C library."""
    return SimpleNamespace(fmu=SimpleNamespace(dll=ctypes.CDLL(None)), runs_python=runs_python)


def test_a_pythonfmu_binary_is_called_through_a_pydll_of_the_same_handle():
    """runs_python: a PyDLL on the same handle, whose raw functions carry ctypes' Python-API flag."""
    loaded = _loaded(True)
    lib = _loop_library(loaded)
    assert isinstance(lib, ctypes.PyDLL)
    assert lib._handle == loaded.fmu.dll._handle
    assert _raw(lib, "getpid")._flags_ & ctypes._FUNCFLAG_PYTHONAPI
    assert _raw(lib, "getpid")() == _raw(loaded.fmu.dll, "getpid")()


def test_another_binary_keeps_fmpys_cdll():
    """Not runs_python: the FMU's own CDLL, whose functions release the GIL (no Python-API flag)."""
    loaded = _loaded(False)
    lib = _loop_library(loaded)
    assert lib is loaded.fmu.dll
    assert not _raw(lib, "getpid")._flags_ & ctypes._FUNCFLAG_PYTHONAPI
