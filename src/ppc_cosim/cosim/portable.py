"""``ppc-cosim build --portable``: vendor what an FMU imports into its ``resources/site-packages``.

A regular FMU needs numpy and pin installed in the host's CPython 3.11. A
portable one carries them, so that the host needs only CPython 3.11 itself:

1. A probe (a subprocess of the build interpreter) imports the FMU's script
   from its staged resources, instantiates the class and takes one step; the
   third-party top-level packages it then has in ``sys.modules`` (numpy,
   pinocchio, coal; not pythonfmu, which the FMU carries anyway) are the ones
   vendored, each at its path relative to the site-packages folder that holds
   it (pinocchio's wheel puts it under ``cmeel.prefix/lib/python3.11/site-packages``),
   so their ``$ORIGIN``-relative RUNPATHs still find their libraries.
2. Of those packages every file is taken but headers, static libraries,
   type stubs, Cython sources, tests and caches (:func:`_wanted`).
3. The shared libraries outside the packages (``numpy.libs``,
   ``cmeel.prefix/lib``) are the ``DT_NEEDED`` closure of the extension
   modules taken, resolved through their RUNPATHs as the dynamic loader
   does; what resolves outside site-packages (libstdc++, libgomp, libz) is
   left to the system and listed in :attr:`Vendored.system_libraries`.
4. The ``*.dist-info`` folders of the distributions whose files were taken
   go along (their licences and metadata); their ``Requires-Dist`` on numpy
   gives the oldest numpy the vendored packages accept, which the entry
   module checks when a Python host has imported its own numpy.
5. ``resources/site-packages/VENDORED.txt`` (:meth:`Vendored.manifest`) lists
   the distributions taken and the libraries left to the system.
"""

from __future__ import annotations

import json
import os
import re
import site
import subprocess
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from ..errors import PpcCosimError
from .elf import dynamic_dependencies

__all__ = ["MANIFEST", "VENDOR_FOLDER", "Vendored", "probe_imports", "vendor"]

VENDOR_FOLDER = "site-packages"
"""The folder under resources/ that holds the vendored packages."""

MANIFEST = "VENDORED.txt"
"""The file in that folder that says what was vendored and what the host's system must provide."""

_SKIPPED_DIRS = frozenset({"__pycache__", "tests", "include", "_examples"})
_SKIPPED_SUFFIXES = frozenset(
    {".h", ".hpp", ".hxx", ".c", ".cpp", ".pyx", ".pxd", ".pyi", ".a", ".pc", ".cmake"}
)
_SKIPPED_PACKAGES = frozenset({"pythonfmu"})  # pythonfmu's builder puts its own copy in every FMU

PROBE = r"""
import importlib, json, os, site, sys
resources, module_name, class_name = sys.argv[1:4]
sys.path.insert(0, resources)
startup = set(sys.modules)  # what site imported (.pth files) is not the FMU's
slave = getattr(importlib.import_module(module_name), class_name)(instance_name="probe", resources=resources)
slave.setup_experiment(0.0, None, None)
slave.enter_initialization_mode()
slave.exit_initialization_mode()
slave.do_step(0.0, 1e-3)
roots = [os.path.realpath(p) + os.sep for p in [*site.getsitepackages(), site.getusersitepackages()]]
found = {}
for name in set(sys.modules) - startup:
    top = sys.modules.get(name.split(".")[0])
    origin = getattr(top, "__file__", None)
    if not origin:
        continue
    origin = os.path.realpath(origin)
    inside = origin.startswith(os.path.realpath(resources) + os.sep)
    if inside or not any(origin.startswith(r) for r in roots):
        continue
    is_package = os.path.basename(origin) == "__init__.py"
    found[top.__name__] = os.path.dirname(origin) if is_package else origin
print("\n" + json.dumps(found))
"""
"""``python -c PROBE RESOURCES MODULE CLASS``: its last line is {top-level package: its folder or file}."""


@dataclass
class Vendored:
    """The files of a portable FMU's ``resources/site-packages`` and what its entry module needs."""

    files: dict[str, Path] = field(default_factory=dict)
    """{path under resources/site-packages: source file}."""
    paths: tuple[str, ...] = ()
    """sys.path entries relative to resources/site-packages ("" is the folder itself)."""
    numpy_minimum: tuple[int, ...] = ()
    """The oldest numpy the vendored distributions accept (their Requires-Dist), () if they name none."""
    system_libraries: tuple[str, ...] = ()
    """The DT_NEEDED names that resolve outside site-packages (the host's system provides them)."""
    distributions: tuple[str, ...] = ()
    """"name version" of every distribution whose files were taken."""

    def manifest(self, python: str) -> str:
        """The text of :data:`MANIFEST` for FMUs built with the CPython named ``python`` (e.g. "3.11")."""
        lines = [f"Vendored by ppc-cosim build --portable for CPython {python} on {sys.platform}:"]
        lines += [f"  {name}" for name in self.distributions]
        lines += [
            "Needed from the host's system (not vendored):",
            *(f"  {name}" for name in self.system_libraries),
        ]
        return "\n".join(lines) + "\n"


def probe_imports(resources: Path, module: str, cls: str) -> dict[str, Path]:
    """{top-level package: folder or module file} of what the FMU imports from outside its resources."""
    result = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", PROBE, str(resources), module, cls],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    if result.returncode != 0:
        tail = result.stderr.strip().splitlines()[-1:] or ["no message"]
        raise PpcCosimError(f"cannot probe what {cls} imports (needed for --portable): {tail[0]}")
    found = json.loads(result.stdout.strip().splitlines()[-1])
    return {name: Path(path) for name, path in found.items() if name not in _SKIPPED_PACKAGES}


def _site_roots() -> list[Path]:
    """The build interpreter's site-packages folders, longest first."""
    roots = {Path(p).resolve() for p in [*site.getsitepackages(), site.getusersitepackages()]}
    return sorted(roots, key=lambda p: len(p.parts), reverse=True)


def _relative_to_site(path: Path, roots: list[Path]) -> Path:
    """``path`` relative to the outermost site-packages folder that holds it."""
    holders = [root for root in roots if path.is_relative_to(root)]
    if not holders:
        raise PpcCosimError(f"{path} is not in a site-packages folder of {sys.executable}: cannot vendor it")
    return path.relative_to(min(holders, key=lambda p: len(p.parts)))


def _wanted(path: Path) -> bool:
    """Whether a file of a vendored package goes into the FMU (no headers, tests, stubs, caches)."""
    return not (_SKIPPED_DIRS.intersection(path.parts[:-1]) or path.suffix in _SKIPPED_SUFFIXES)


def _package_files(location: Path, roots: list[Path]) -> dict[str, Path]:
    """{path relative to site-packages: file} of one vendored package (a folder or a module file)."""
    sources = [location] if location.is_file() else sorted(p for p in location.rglob("*") if p.is_file())
    return {
        _relative_to_site(p, roots).as_posix(): p
        for p in sources
        if _wanted(p.relative_to(location.parent)) and not p.is_symlink()
    }


def _library_closure(objects: list[Path], roots: list[Path]) -> tuple[dict[str, Path], set[str]]:
    """({relative path: file} of the DT_NEEDED closure inside site-packages, names resolved elsewhere)."""
    taken: dict[str, Path] = {}
    system: set[str] = set()
    pending = list(objects)
    while pending:
        needed, folders = dynamic_dependencies(pending.pop())
        for name in needed:
            found = next((Path(f) / name for f in folders if (Path(f) / name).is_file()), None)
            if found is None or not any(found.resolve().is_relative_to(r) for r in roots):
                system.add(name)
                continue
            relative = _relative_to_site(Path(os.path.normpath(found)), roots).as_posix()
            if relative not in taken:
                taken[relative] = found.resolve()
                pending.append(found.resolve())
    return taken, system


def _record(dist: metadata.Distribution) -> list[str]:
    """The real paths of the files a distribution's RECORD lists."""
    base = str(Path(str(dist.locate_file(""))).resolve())
    return [os.path.normpath(os.path.join(base, f)) for f in dist.files or ()]


def _distributions_of(files: dict[str, Path]) -> list[tuple[metadata.Distribution, list[str]]]:
    """(distribution, its RECORD's paths) of the installed distributions that own one of ``files``."""
    sources = {str(p) for p in files.values()}
    records = ((dist, _record(dist)) for dist in metadata.distributions())
    return [(dist, record) for dist, record in records if not sources.isdisjoint(record)]


def _numpy_minimum(distributions: list[metadata.Distribution]) -> tuple[int, ...]:
    """The highest ``numpy>=X.Y`` lower bound in the distributions' requirements (() if none)."""
    bounds: list[tuple[int, ...]] = [()]
    for dist in distributions:
        for requirement in dist.requires or ():
            match = re.match(r"numpy\s*([^;]*)", requirement)
            if match and "extra ==" not in requirement:
                found = re.findall(r">=\s*(\d+(?:\.\d+)*)", match[1])
                bounds += [tuple(map(int, bound.split("."))) for bound in found]
    return max(bounds)


def vendor(packages: dict[str, Path]) -> Vendored:
    """The files and facts of a portable FMU that imports ``packages`` (from :func:`probe_imports`)."""
    roots = _site_roots()
    files: dict[str, Path] = {}
    for location in packages.values():
        files.update(_package_files(location, roots))
    extensions = [p for p in files.values() if p.name.endswith(".so")]
    libraries, system = _library_closure(extensions, roots)
    files.update(libraries)
    owned = _distributions_of(files)
    owners = [dist for dist, _ in owned]
    for _, record in owned:  # their licences and metadata
        for name in record:
            source = Path(name)
            in_info = any(part.endswith(".dist-info") for part in source.parts)
            if in_info and source.name != "RECORD" and source.is_file():
                files[_relative_to_site(source, roots).as_posix()] = source
    paths = sorted({_relative_to_site(loc.resolve(), roots).parent.as_posix() for loc in packages.values()})
    return Vendored(
        files=files,
        paths=tuple("" if p == "." else p for p in paths),
        numpy_minimum=_numpy_minimum(owners),
        system_libraries=tuple(sorted(system)),
        distributions=tuple(sorted(f"{d.metadata['Name']} {d.version}" for d in owners)),
    )
