"""Fixtures of the FMI 3.0 tests: the FMUs (``fmi3_fmus``, tests/conftest.py) opened with fmpy's FMU3Slave.

:class:`Fmi3Instance` has the interface of the FMI 2.0 harness's FmuInstance
(tests/conftest.py) that the closed loop uses (initialise, get, set, slave,
close), so ``closed_loop(fmus, opener=Fmi3Instance)`` runs the same loop on FMI 3.0 FMUs and
``open_fmu_instance(path, name, opener=Fmi3Instance)`` opens one, closed after the test.

The master's tests use ``tiny3_fmu``, a tiny FMI 3.0 test FMU (tests/fmi3/fmus/fmi3_tiny_vector.py).
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import shutil
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

TINY3_SCRIPT = Path(__file__).parent / "fmus" / "fmi3_tiny_vector.py"


class Fmi3Instance:
    """One FMI 3.0 FMU instance through fmpy's FMU3Slave; vectors are array variables by name."""

    def __init__(
        self,
        path: Path,
        name: str,
        start: Mapping[str, Any] | None = None,
        *,
        initialise: bool = True,
        unzipped: Path | None = None,
    ) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave

        self.description = read_model_description(str(path))
        self._own_folder = unzipped is None
        self.folder = Path(extract(str(path))) if unzipped is None else unzipped
        self.variables = {v.name: v for v in self.description.modelVariables}
        self._sizes: dict[str, int] = {}
        self.log: list[tuple[int, str]] = []
        self.slave = FMU3Slave(
            guid=self.description.guid,
            unzipDirectory=str(self.folder),
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(loggingOn=True, logMessage=self._logged)
        self.closed = False
        if initialise:
            self.initialise(start)

    def _logged(self, environment: Any, status: int, category: bytes, message: bytes) -> None:
        self.log.append((status, message.decode(errors="replace")))

    def size(self, name: str) -> int:
        """Elements of the variable ``name`` (1 for a scalar)."""
        if name not in self._sizes:
            dimensions = self.variables[name].dimensions
            self._sizes[name] = int(np.prod([int(d.start) for d in dimensions])) if dimensions else 1
        return self._sizes[name]

    def initialise(self, start: Mapping[str, Any] | None = None, time: float = 0.0) -> None:
        """enterInitializationMode, the start values, exitInitializationMode."""
        self.slave.enterInitializationMode(startTime=time)
        for name, value in (start or {}).items():
            self.set_value(name, value)
        self.slave.exitInitializationMode()

    def set_value(self, name: str, value: Any) -> None:
        """Set one variable (a Float64 array from a sequence) through the setter of its type."""
        variable = self.variables[name]
        if variable.type == "Float64":
            self.slave.setFloat64([variable.valueReference], [float(v) for v in np.atleast_1d(value)])
        elif variable.type == "Int32":
            self.slave.setInt32([variable.valueReference], [int(value)])
        else:
            self.slave.setString([variable.valueReference], [str(value)])

    def get(self, *names: str) -> np.ndarray:
        """The Float64 values of the named variables, concatenated."""
        refs = [self.variables[name].valueReference for name in names]
        count = sum(self.size(name) for name in names)
        return np.array(self.slave.getFloat64(refs, nValues=count))

    def set(self, names: str | Sequence[str], values: Sequence[float]) -> None:
        """Set the Float64 variables ``names`` (one name or several, concatenated) to ``values``."""
        names = [names] if isinstance(names, str) else list(names)
        refs = [self.variables[name].valueReference for name in names]
        self.slave.setFloat64(refs, [float(v) for v in values])

    def messages(self) -> list[str]:
        """Every message the instance logged."""
        return [message for _, message in self.log]

    def close(self) -> None:
        """Terminate and free the instance; remove its extracted files (if it extracted them)."""
        if self.closed:
            return
        self.closed = True
        self.slave.terminate()
        self.slave.freeInstance()
        if self._own_folder:
            shutil.rmtree(self.folder, ignore_errors=True)


@pytest.fixture(scope="session")
def fmi3_unzipped(fmi3_fmus) -> Iterator[dict[str, Path]]:
    """Each FMI 3.0 FMU extracted once (for tests that open many instances)."""
    from fmpy import extract

    root = Path(tempfile.mkdtemp(prefix="ppc_cosim_fmi3_"))
    yield {name: Path(extract(str(path), unzipdir=str(root / name))) for name, path in fmi3_fmus.items()}
    shutil.rmtree(root, ignore_errors=True)


def raw_do_step(instance: Fmi3Instance, t: float, h: float, preset: bool) -> tuple[bool, bool, bool]:
    """fmi3DoStep with eventHandlingNeeded, terminateSimulation, earlyReturn preset to ``preset``."""
    from fmpy.fmi3 import fmi3Boolean, fmi3Float64

    flags = [fmi3Boolean(preset) for _ in range(3)]
    last = fmi3Float64()
    instance.slave.fmi3DoStep(
        instance.slave.component,
        t,
        h,
        fmi3Boolean(True),
        *(ctypes.byref(f) for f in flags),
        ctypes.byref(last),
    )
    return tuple(bool(f.value) for f in flags)  # type: ignore[return-value]


@pytest.fixture(scope="session")
def tiny3_fmu(tmp_path_factory) -> Path:
    """Fmi3TinyVector.fmu (tests/fmi3/fmus/fmi3_tiny_vector.py), an FMI 3.0 co-simulation FMU."""
    from pythonfmu3.builder import FmuBuilder

    out = tmp_path_factory.mktemp("fmi3_test_fmus")
    with contextlib.redirect_stdout(io.StringIO()):
        path = FmuBuilder.build_FMU(TINY3_SCRIPT, dest=out)
    sys.modules.pop(TINY3_SCRIPT.stem, None)  # the FMU imports its own copy of the script
    return Path(path)
