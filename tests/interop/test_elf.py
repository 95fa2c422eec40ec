"""The ELF reader of ppc_cosim.cosim.elf against patchelf, an independent tool, on the wheels' libraries."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy
import pinocchio
import pytest

from ppc_cosim.cosim.build import patchelf_executable
from ppc_cosim.cosim.elf import dynamic_dependencies

LIBRARIES = [
    *Path(numpy.__file__).parent.glob("_core/_multiarray_umath*.so"),
    *Path(pinocchio.__file__).parent.glob("pinocchio_pywrap_default*.so"),
    *sorted(Path(pinocchio.__file__).parents[3].glob("libcoal*.so")),
]


@pytest.mark.parametrize("library", LIBRARIES, ids=lambda p: p.name)
def test_needed_and_runpath_match_patchelf(library):
    """DT_NEEDED names in order, and the RUNPATH with $ORIGIN replaced by the library's folder."""
    tool = patchelf_executable()
    if tool is None:
        pytest.skip("patchelf is not installed")
    needed = subprocess.run([str(tool), "--print-needed", str(library)], capture_output=True, text=True)
    rpath = subprocess.run([str(tool), "--print-rpath", str(library)], capture_output=True, text=True)
    names, folders = dynamic_dependencies(library)
    assert names == needed.stdout.split()
    expected = [p.replace("$ORIGIN", str(library.parent)) for p in rpath.stdout.strip().split(":") if p]
    assert folders == expected
