"""``ppc-cosim build``: turn the pythonfmu scripts into FMUs.

Every FMU carries the robot description as ``resources/robot.urdf`` and the
FMU-side part of :mod:`ppc_cosim` (:data:`FMU_SIDE`: the models and the FMI
plumbing, so a host needs numpy and pin installed, not this package; with
``portable`` the FMU carries those too: :mod:`ppc_cosim.cosim.portable`).
Script file names are unique (pythonfmu loads FMUs whose scripts share a
name into one module: upstream issue #228).

``ppc-cosim build --fmi 3`` builds the same FMUs as FMI 3.0 FMUs with pythonfmu3
(:mod:`ppc_cosim.cosim.build_fmi3`, docs/fmi3.md), into another folder.

What the build changes in pythonfmu 0.7.0's output (docs/other-tools.md):

- an entry module (:mod:`ppc_cosim.cosim.fmu_entry`), named in
  ``resources/slavemodule.txt``, that balances the reference pythonfmu's
  ``findClass`` steals at every fmi2Instantiate, makes libpython global for
  hosts that dlopen with ``RTLD_LOCAL``, and reports a failed import in one
  line on stderr;
- in the linux64 binary, ``finalizePythonInterpreter`` (run by the library's
  ELF destructor) returns at once: at process exit it read freed memory
  (:mod:`ppc_cosim.cosim.exit_hook`);
- on Linux, for plain C hosts (the binary does not link libpython, so a host
  that dlopens it fails with ``undefined symbol: _Py_NoneStruct``): with the
  PyPI ``patchelf`` tool the build records the build interpreter's libpython
  in the binary (DT_NEEDED ``libpython3.X.so.1.0`` and a RUNPATH to its
  ``LIBDIR``).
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
from typing import TextIO
from xml.etree import ElementTree

from ..errors import PpcCosimError
from ..models.robots import PAPER_URDF
from .exit_hook import disable_exit_hook
from .fmu_documentation import DOCUMENTATION, documentation_html, with_default_experiment
from .fmu_entry import ENTRY_MARKER, ENTRY_TEMPLATE, EntryFacts, entry_text
from .fmu_loader import GUID_RESOURCE
from .portable import MANIFEST, VENDOR_FOLDER, Vendored, probe_imports, vendor
from .robot_build import fmus_for_robot, in_users_terms, staged_output

__all__ = [
    "ENTRY_TEMPLATE",
    "ENTRY_MARKER",
    "FmuRecipe",
    "LibpythonWarning",
    "RECIPES",
    "DEFAULT_OUT",
    "build_fmus",
    "fmi_version_of",
    "recipes_for",
    "refuse_other_edition",
    "staged_robot",
    "libpython",
    "patch_linux_binary",
    "patchelf_executable",
    "script_path",
]

PACKAGE_DIR = Path(__file__).resolve().parent.parent

FMU_SIDE = ("__init__.py", "errors.py", "models", "fmi", "fmi3")
"""What of :mod:`ppc_cosim` an FMU carries: the models and the FMI plumbing of both editions."""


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
    FmuRecipe("JointTrajectory", "plant_fmu", "joint_trajectory_slave.py"),
)


class LibpythonWarning(UserWarning):
    """The build could not record the libpython dependency: C hosts will not load the FMUs."""


DEFAULT_OUT = {"2.0": "fmus", "3.0": "fmus3"}
"""The default output folder of each FMI edition's FMUs."""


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


def _record_libpython(data: bytes, name: str, support: tuple[Path, Path]) -> bytes:
    """The linux64 binary ``data`` with libpython as a DT_NEEDED and its folder as RUNPATH (patchelf)."""
    lib, tool = support
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_patch_") as tmp:
        binary = Path(tmp) / Path(name).name
        binary.write_bytes(data)
        command = [str(tool), "--add-needed", lib.name, "--set-rpath", str(lib.parent), str(binary)]
        result = subprocess.run(command, capture_output=True, text=True, check=False)
        if result.returncode != 0:
            raise PpcCosimError(f"patchelf failed on {name}: {result.stderr.strip()}")
        return binary.read_bytes()


def patch_linux_binary(
    contents: dict[str, bytes], fmu: Path, folder: str, support: tuple[Path, Path] | None
) -> None:
    """In an FMU's ``contents``, disable the exit hook of the one ``folder*.so`` (and record libpython).

    ``support``: (libpython, patchelf), or None to leave the dependencies alone.
    """
    binaries = [n for n in contents if n.startswith(folder) and n.endswith(".so")]
    if len(binaries) > 1 or (support is not None and not binaries):
        raise PpcCosimError(f"{fmu}: expected one {folder}*.so, found {binaries}")
    for name in binaries:
        contents[name] = disable_exit_hook(contents[name], f"{fmu.name}:{name}")
        if support is not None:
            contents[name] = _record_libpython(contents[name], f"{fmu.name}:{name}", support)


def _finish_fmu(
    fmu: Path,
    module: str,
    cls: str,
    support: tuple[Path, Path] | None,
    vendored: tuple[Vendored, Path] | None = None,
) -> None:
    """Add the entry module (and the vendored packages) and patch the linux64 binary.

    The binary's exit hook is always disabled; with ``support`` (libpython,
    patchelf) the binary also records libpython for C hosts. ``vendored``:
    the packages of a portable FMU and the archive of them
    (:func:`_vendored_archive`) the FMU's own files are appended to.
    """
    with zipfile.ZipFile(fmu) as archive:
        infos = archive.infolist()
        contents = {info.filename: archive.read(info) for info in infos}
    patch_linux_binary(contents, fmu, "binaries/linux64/", support)
    entry = f"{module}_entry"
    contents["resources/slavemodule.txt"] = entry.encode()
    contents["modelDescription.xml"] = with_default_experiment(contents["modelDescription.xml"])
    guid = ElementTree.fromstring(contents["modelDescription.xml"]).get("guid", "")
    facts = EntryFacts(vendored[0].paths, vendored[0].numpy_minimum) if vendored else None
    staged = fmu.with_name(fmu.name + ".tmp")
    if vendored:
        shutil.copyfile(vendored[1], staged)
    with zipfile.ZipFile(staged, "a" if vendored else "w", zipfile.ZIP_DEFLATED) as archive:
        for info in infos:
            archive.writestr(info, contents[info.filename])
        archive.writestr(f"resources/{entry}.py", entry_text(cls, module, cls, facts))
        archive.writestr(f"resources/{GUID_RESOURCE}", guid)
        archive.writestr(DOCUMENTATION, documentation_html(contents["modelDescription.xml"]))
    os.replace(staged, fmu)


def _vendored_archive(vendored: Vendored, target: Path) -> Path:
    """A zip of the vendored packages (and their manifest) under resources/site-packages.

    Deflating them is most of a portable build, so it is done once for all the
    FMUs that vendor the same files, and each FMU's own files are appended to a copy.
    """
    python = ".".join(map(str, sys.version_info[:2]))
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(f"resources/{VENDOR_FOLDER}/{MANIFEST}", vendored.manifest(python))
        for relative, source in sorted(vendored.files.items()):
            archive.write(source, f"resources/{VENDOR_FOLDER}/{relative}")
    return target


def _imports_of(fmu: Path, module: str, cls: str) -> dict[str, Path]:
    """What the FMU imports from outside its resources (a probe on its extracted resources)."""
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_probe_") as tmp:
        with zipfile.ZipFile(fmu) as archive:
            for info in archive.infolist():
                if info.filename.startswith("resources/"):
                    archive.extract(info, tmp)
        return probe_imports(Path(tmp) / "resources", module, cls)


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


def staged_robot(robot_urdf: Path, folder: Path) -> Path:
    """``robot_urdf`` (checked before, :func:`~.robot_build.fmus_for_robot`) copied to
    ``folder/robot.urdf``, the FMUs' resource."""
    staged = folder / "robot.urdf"  # ppc_cosim.fmi.slave.ROBOT_RESOURCE
    shutil.copyfile(robot_urdf, staged)
    return staged


def fmi_version_of(fmu: Path) -> str | None:
    """The ``fmiVersion`` of an FMU file's model description (None if it cannot be read)."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            return ElementTree.fromstring(archive.read("modelDescription.xml")).get("fmiVersion")
    except (zipfile.BadZipFile, KeyError, OSError, ElementTree.ParseError):
        return None


def refuse_other_edition(out_dir: Path, recipes: list[FmuRecipe], version: str) -> None:
    """PpcCosimError if ``out_dir`` holds one of the recipes' FMUs of another FMI version.

    The FMI 2.0 and 3.0 FMUs of a model share their file name, so they go to different
    folders (defaults ``fmus`` and ``fmus3``): a build never overwrites the other edition.
    """
    for recipe in recipes:
        existing = out_dir / f"{recipe.name}.fmu"
        found = fmi_version_of(existing) if existing.is_file() else None
        if found is not None and found != version:
            raise PpcCosimError(
                f"{existing} is an FMI {found} FMU; build the FMI {version} FMUs into another folder"
                f" (--out; default {DEFAULT_OUT[version]})"
            )


def recipes_for(
    out_dir: Path, robot_urdf: Path, names: list[str] | None, version: str, stream: TextIO | None = None
) -> list[FmuRecipe]:
    """The recipes to build for ``robot_urdf`` (``names``, default all the robot can have; notes on
    ``stream``, default stderr), after refusing an ``out_dir`` holding another FMI version's FMUs."""
    known = {r.name: r for r in RECIPES}
    wanted, notes = fmus_for_robot(robot_urdf, names, list(known))
    for note in notes:
        print(f"ppc-cosim build: {note}", file=stream or sys.stderr)
    recipes = [known[n] for n in wanted]
    refuse_other_edition(out_dir, recipes, version)
    return recipes


def build_fmus(
    out_dir: str | Path = "fmus",
    robot_urdf: str | Path = PAPER_URDF,
    names: list[str] | None = None,
    quiet: bool = True,
    c_host: bool = True,
    portable: bool = False,
    stream: TextIO | None = None,
) -> list[Path]:
    """Build the FMUs named in ``names`` (default: all the robot can have) into ``out_dir``; return
    their paths. They reach ``out_dir`` only if every one was built (:func:`staged_output`); errors
    name ``robot_urdf``, never a temporary copy. Notes (an FMU left out, the end-effector frame)
    go to ``stream`` (default stderr), one line each.

    ``c_host`` (default on): on Linux, record the libpython dependency so that
    a plain C host can load the FMUs; a warning (:class:`LibpythonWarning`)
    replaces it when the interpreter has no shared libpython or patchelf is
    missing. ``portable``: vendor what each FMU imports (numpy, pin and its
    libraries) into its ``resources/site-packages`` (:mod:`ppc_cosim.cosim.portable`).
    """
    out_dir, robot_urdf = Path(out_dir), Path(robot_urdf)
    recipes = recipes_for(out_dir, robot_urdf, names, "2.0", stream)
    support = _c_host_support() if c_host else None
    with staged_output(out_dir) as staging:
        built = _build_all(recipes, robot_urdf, staging, quiet, support, portable)
    return [out_dir / fmu.name for fmu in built]


def _build_all(
    recipes: list[FmuRecipe],
    robot_urdf: Path,
    out_dir: Path,
    quiet: bool,
    support: tuple[Path, Path] | None,
    portable: bool,
) -> list[Path]:
    """Build and finish the FMUs of ``recipes`` into ``out_dir`` (:func:`build_fmus`)."""
    built: list[tuple[Path, str, str]] = []
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_build_") as tmp:
        robot = staged_robot(Path(robot_urdf), Path(tmp))
        staged_core = _stage_fmu_side(Path(tmp) / "ppc_cosim")
        for recipe in recipes:
            built.append(_pythonfmu_build(recipe, [robot, staged_core], out_dir, quiet, robot_urdf))

    with tempfile.TemporaryDirectory(prefix="ppc_cosim_vendor_") as tmp:
        archives: dict[tuple[tuple[str, Path], ...], tuple[Vendored, Path]] = {}  # one per set of imports
        for fmu, module, cls in built:
            key = tuple(sorted(_imports_of(fmu, module, cls).items())) if portable else ()
            if portable and key not in archives:
                packages = vendor(dict(key))
                archives[key] = (packages, _vendored_archive(packages, Path(tmp) / f"{len(archives)}.zip"))
            _finish_fmu(fmu, module, cls, support, archives.get(key))
    return [fmu for fmu, _, _ in built]


def _pythonfmu_build(
    recipe: FmuRecipe, project_files: list[Path], out_dir: Path, quiet: bool, robot_urdf: Path
) -> tuple[Path, str, str]:
    """pythonfmu's FMU of one recipe: (its path, the script's module name, the slave class name).

    pythonfmu instantiates the slave on its own copy of the robot description: a failure there is
    re-raised as one line naming ``robot_urdf``.
    """
    from pythonfmu.builder import FmuBuilder, get_model_class

    script = script_path(recipe)
    if not script.is_file():
        raise PpcCosimError(f"FMU script {script} for {recipe.name} is missing")
    sink = io.StringIO()
    logging.getLogger("pythonfmu").setLevel(logging.WARNING)
    try:
        with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
            fmu = Path(
                FmuBuilder.build_FMU(
                    script,
                    dest=out_dir / f"{recipe.name}.fmu",
                    project_files=project_files,
                    canGetAndSetFMUstate=True,
                    canSerializeFMUstate=True,
                )
            )
            cls = get_model_class(script).__name__
    except Exception as exc:  # a slave refusing the robot, or pythonfmu failing: one line, the user's file
        message = in_users_terms(str(exc) or type(exc).__name__, robot_urdf)
        raise PpcCosimError(f"{recipe.name}.fmu: {message}") from None
    finally:
        sys.modules.pop(script.stem, None)
    return fmu, script.stem, cls
