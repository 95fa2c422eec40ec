"""``ppc-cosim build``: turn the pythonfmu scripts into FMUs.

Every FMU carries the robot description as ``resources/robot.urdf`` and the
FMU-side part of :mod:`ppc_cosim` (:data:`FMU_SIDE`: the models and the FMI
plumbing, so a host needs numpy and pin installed, not this package).
Script file names are unique (pythonfmu loads FMUs whose scripts share a
name into one module: upstream issue #228).

Every FMU gets a small entry module (:data:`ENTRY_TEMPLATE`), named in
``resources/slavemodule.txt``, that imports the slave class. It works around
two problems of pythonfmu 0.7.0's binary:

- its ``findClass`` releases a reference to the module's globals that it
  never took (``Py_DECREF`` of the borrowed ``PyModule_GetDict``) at every
  fmi2Instantiate, so after a few instances of one FMU in a process the
  dict is freed and the process crashes; the entry module adds one
  unowned reference (Py_IncRef) per instantiation, which balances it;
- on Linux the build makes the FMUs loadable by a plain C host (see
  docs/other-tools.md): the binary does not link libpython, so a host that
  dlopens it fails with ``undefined symbol: _Py_NoneStruct``. With the PyPI
  ``patchelf`` tool the build records the build interpreter's libpython in
  the binary (DT_NEEDED ``libpython3.X.so.1.0`` and a RUNPATH to its
  ``LIBDIR``), and the entry module makes that libpython global before the
  slave imports numpy, so a host that dlopens with ``RTLD_LOCAL`` (most do)
  works too.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import logging
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from ..errors import PpcCosimError
from ..models.robot import RobotModel
from ..models.robots import PAPER_URDF

__all__ = [
    "ENTRY_TEMPLATE",
    "ENTRY_MARKER",
    "FmuRecipe",
    "LibpythonWarning",
    "RECIPES",
    "build_fmus",
    "libpython",
    "patchelf_executable",
    "script_path",
]

PACKAGE_DIR = Path(__file__).resolve().parent.parent

FMU_SIDE = ("__init__.py", "errors.py", "models", "fmi")
"""What of :mod:`ppc_cosim` an FMU carries: the models and the FMI plumbing, no orchestration."""


@dataclass(frozen=True)
class FmuRecipe:
    """One FMU: its model identifier and the pythonfmu script that defines it."""

    name: str
    package: str
    script: str


RECIPES: tuple[FmuRecipe, ...] = (
    FmuRecipe("Manipulator", "plant_fmu", "manipulator_slave.py"),
    FmuRecipe("Reference", "plant_fmu", "reference_slave.py"),
    FmuRecipe("PPC_STSMC", "controller_fmu", "ppc_stsmc_slave.py"),
    FmuRecipe("SMC", "controller_fmu", "smc_slave.py"),
    FmuRecipe("TSMC", "controller_fmu", "tsmc_slave.py"),
    FmuRecipe("FTSMC", "controller_fmu", "ftsmc_slave.py"),
)

ENTRY_TEMPLATE = '''\
"""Entry module of the {model} FMU, written by ppc-cosim build (docs/other-tools.md).

pythonfmu imports the module named in slavemodule.txt: this one; then, at
every fmi2Instantiate, its findClass executes this file again with this
module's globals and afterwards releases one reference to them that it never
took (pythonfmu 0.7.0). Every execution after the import therefore adds one
reference that no object owns (Py_IncRef), so the globals' count stays true:
without it they are freed after a few instances (which crashed the process).
The reference must not be held by a container: a list of the globals kept in
the globals (an earlier version) makes the garbage collector count those
references as internal, and at interpreter exit the globals were freed
before their module was cleared (a crash in Py_Finalize).

Python's extension modules (numpy, pinocchio, most of the standard library) do not
link libpython; they take its symbols from the process's global scope. A C
host that dlopens this FMU with RTLD_LOCAL loads libpython (a DT_NEEDED of
the binary) into a local scope only, and importing numpy then fails with
"undefined symbol". Re-opening the libpython already mapped in the process
with RTLD_GLOBAL (through _imp, a built-in module: ctypes is itself an
extension module) puts it into the global scope. It is a no-op in a Python
host, and nothing is loaded that was not mapped already.
"""


def _make_libpython_global():
    import os
    import sys

    if not hasattr(sys, "setdlopenflags") or not os.path.exists("/proc/self/maps"):
        return
    stem = "libpython" + ".".join(map(str, sys.version_info[:2]))
    with open("/proc/self/maps") as maps:
        paths = [line.split(None, 5)[-1].strip() for line in maps]
    mapped = sorted({{p for p in paths if os.path.basename(p).startswith(stem)}})
    if not mapped:
        return
    import _imp
    from importlib.machinery import ModuleSpec

    flags = sys.getdlopenflags()
    sys.setdlopenflags(os.RTLD_NOW | os.RTLD_GLOBAL)
    try:
        _imp.create_dynamic(ModuleSpec("_ppc_cosim_libpython", None, origin=mapped[0]))
    except ImportError:
        pass  # expected: libpython has no PyInit function; the dlopen is what counts
    finally:
        sys.setdlopenflags(flags)


def _balance_pythonfmu_decref():
    executions = globals().get("{marker}", 0)
    globals()["{marker}"] = executions + 1
    if executions:  # a findClass execution: pythonfmu releases one reference it never took
        import ctypes

        ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


_make_libpython_global()
_balance_pythonfmu_decref()
from {module} import {cls}  # noqa: E402, F401
'''
"""Text of ``resources/<script>_entry.py`` (formatted with model, module, cls and marker)."""

ENTRY_MARKER = "_EXECUTIONS"
"""Name the entry modules define in their globals: they balance pythonfmu themselves."""


class LibpythonWarning(UserWarning):
    """The build could not record the libpython dependency: C hosts will not load the FMUs."""


GUID_RESOURCE = "guid.txt"
"""The GUID of the build, kept in resources/ so a host can detect a mismatched modelDescription.xml."""


def script_path(recipe: FmuRecipe) -> Path:
    """Where the recipe's script is installed (the package directory of plant_fmu/controller_fmu)."""
    spec = importlib.util.find_spec(recipe.package)
    if spec is None or not spec.submodule_search_locations:
        raise PpcCosimError(f"package {recipe.package} is not installed: reinstall ppc-cosim")
    return Path(next(iter(spec.submodule_search_locations))) / recipe.script


def libpython() -> tuple[Path | None, str]:
    """The build interpreter's shared libpython (``LIBDIR/INSTSONAME``), or None and why not."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None, (
            f"the build interpreter {sys.executable} has no shared libpython (Py_ENABLE_SHARED=0);"
            " build with a Python configured with --enable-shared"
            " (pyenv: PYTHON_CONFIGURE_OPTS=--enable-shared)"
        )
    libdir, soname = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    path = Path(libdir or "") / (soname or "")
    if not soname or not path.is_file():
        return None, f"the shared libpython {path} of {sys.executable} does not exist"
    return path, ""


def patchelf_executable() -> Path | None:
    """The ``patchelf`` program of the PyPI package (next to this interpreter's scripts), if any."""
    candidate = Path(sysconfig.get_path("scripts")) / "patchelf"
    if candidate.is_file():
        return candidate
    found = shutil.which("patchelf")
    return Path(found) if found else None


def _c_host_support() -> tuple[Path, Path] | None:
    """(libpython, patchelf) when the FMUs can be made loadable by a C host; else warn once and None."""
    if sys.platform != "linux":
        return None  # only the linux64 binary is patched, and only on Linux
    lib, reason = libpython()
    tool = patchelf_executable()
    if lib is None or tool is None:
        reason = reason or "the patchelf program (PyPI package patchelf, a dependency) is not installed"
        warnings.warn(
            f"FMUs built without the libpython dependency ({reason}): they work in Python hosts (FMPy)"
            " but a C host cannot load them",
            LibpythonWarning,
            stacklevel=3,
        )
        return None
    return lib, tool


def _finish_fmu(fmu: Path, module: str, cls: str, support: tuple[Path, Path] | None) -> None:
    """Add the entry module; with ``support`` (libpython, patchelf) also patch the linux64 binary."""
    with zipfile.ZipFile(fmu) as archive:
        infos = archive.infolist()
        contents = {info.filename: archive.read(info) for info in infos}
    if support is not None:
        lib, tool = support
        binaries = [n for n in contents if n.startswith("binaries/linux64/") and n.endswith(".so")]
        if len(binaries) != 1:
            raise PpcCosimError(f"{fmu}: expected one binaries/linux64/*.so, found {binaries}")
        with tempfile.TemporaryDirectory(prefix="ppc_cosim_patch_") as tmp:
            binary = Path(tmp) / Path(binaries[0]).name
            binary.write_bytes(contents[binaries[0]])
            command = [str(tool), "--add-needed", lib.name, "--set-rpath", str(lib.parent), str(binary)]
            result = subprocess.run(command, capture_output=True, text=True, check=False)
            if result.returncode != 0:
                raise PpcCosimError(f"patchelf failed on {fmu.name}: {result.stderr.strip()}")
            contents[binaries[0]] = binary.read_bytes()
    entry = f"{module}_entry"
    contents["resources/slavemodule.txt"] = entry.encode()
    guid = ElementTree.fromstring(contents["modelDescription.xml"]).get("guid", "")
    guid_name = f"resources/{GUID_RESOURCE}"
    entry_name = f"resources/{entry}.py"
    entry_text = ENTRY_TEMPLATE.format(model=cls, module=module, cls=cls, marker=ENTRY_MARKER).encode()
    staged = fmu.with_name(fmu.name + ".tmp")
    with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as archive:
        for info in infos:
            archive.writestr(info, contents[info.filename])
        archive.writestr(entry_name, entry_text)
        archive.writestr(guid_name, guid)
    os.replace(staged, fmu)


def _stage_fmu_side(target: Path) -> Path:
    """Copy the FMU-side part of the package (:data:`FMU_SIDE`) to ``target``; return it."""
    target.mkdir()
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in FMU_SIDE:
        source = PACKAGE_DIR / name
        if source.is_dir():
            shutil.copytree(source, target / name, ignore=skip)
        else:
            shutil.copyfile(source, target / name)
    return target


def build_fmus(
    out_dir: str | Path = "fmus",
    robot_urdf: str | Path = PAPER_URDF,
    names: list[str] | None = None,
    quiet: bool = True,
    c_host: bool = True,
) -> list[Path]:
    """Build the FMUs named in ``names`` (default: all) into ``out_dir``; return their paths.

    ``c_host`` (default on): on Linux, record the libpython dependency and add
    the entry module so that a plain C host can load the FMUs; a warning
    (:class:`LibpythonWarning`) replaces it when the interpreter has no shared
    libpython or patchelf is missing.
    """
    from pythonfmu.builder import FmuBuilder, get_model_class

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    robot_urdf = Path(robot_urdf)
    RobotModel.from_urdf(robot_urdf)  # fail early and clearly on a bad description
    known = {r.name: r for r in RECIPES}
    wanted = names or list(known)
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise PpcCosimError(f"unknown FMU name(s) {unknown}: expected some of {sorted(known)}")
    support = _c_host_support() if c_host else None
    built: list[Path] = []
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_build_") as tmp:
        staged_robot = Path(tmp) / "robot.urdf"
        shutil.copyfile(robot_urdf, staged_robot)
        staged_core = _stage_fmu_side(Path(tmp) / "ppc_cosim")
        for name in wanted:
            recipe = known[name]
            script = script_path(recipe)
            if not script.is_file():
                raise PpcCosimError(f"FMU script {script} for {name} is missing")
            sink = io.StringIO()
            logging.getLogger("pythonfmu").setLevel(logging.WARNING)
            try:
                with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
                    fmu = Path(
                        FmuBuilder.build_FMU(
                            script,
                            dest=out_dir / f"{name}.fmu",
                            project_files=[staged_robot, staged_core],
                            canGetAndSetFMUstate=True,
                            canSerializeFMUstate=True,
                        )
                    )
                    cls = get_model_class(script).__name__
            finally:
                sys.modules.pop(script.stem, None)
            _finish_fmu(fmu, script.stem, cls, support)
            built.append(fmu)
    return built
