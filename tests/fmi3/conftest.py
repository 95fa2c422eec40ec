"""Fixtures of the FMI 3.0 master tests: a tiny FMI 3.0 test FMU built with pythonfmu3, once per session."""

from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path

import pytest

TINY3_SCRIPT = Path(__file__).parent / "fmus" / "fmi3_tiny_vector.py"


@pytest.fixture(scope="session")
def tiny3_fmu(tmp_path_factory) -> Path:
    """Fmi3TinyVector.fmu (tests/fmi3/fmus/fmi3_tiny_vector.py), an FMI 3.0 co-simulation FMU."""
    from pythonfmu3.builder import FmuBuilder

    out = tmp_path_factory.mktemp("fmi3_test_fmus")
    with contextlib.redirect_stdout(io.StringIO()):
        path = FmuBuilder.build_FMU(TINY3_SCRIPT, dest=out)
    sys.modules.pop(TINY3_SCRIPT.stem, None)  # the FMU imports its own copy of the script
    return Path(path)
