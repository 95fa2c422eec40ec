"""Open one FMU file: check it, read its model description, instantiate an FMU2Slave or FMU3Slave.

:func:`read_fmu_description` is the one place where an FMU file is checked
(scenario validation and the master both go through it); the robust file
checks of issue 7 belong there. :func:`open_fmu` extracts the FMU and
instantiates it with logging on and a logger callback that collects every
message and echoes warnings and errors to stderr. FMI 3.0 co-simulation FMUs are
presented scalarised, like FMI 2.0 ones (:mod:`.fmi3_loader`).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import stat
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import TextIO
from xml.etree import ElementTree

from ..errors import FMUFileError
from ..fmi import STDERR_SWITCH
from .fmu_entry import ENTRY_MARKER
from .fmu_logger import STATUS_LABELS, LogRecord, fmi2_callbacks, forget, pin_logger, status_label
from .interrupts import STATE as _INTERRUPTS
from .limits import MAX_FMU_BYTES, MAX_XML_BYTES, LimitError
from .workdir import extraction_dir

__all__ = [
    "GUID_RESOURCE",
    "STATUS_LABELS",
    "FmuVariable",
    "FmuInfo",
    "LogRecord",
    "LoadedFMU",
    "read_fmu_description",
    "fmi_version",
    "open_fmu",
    "pin_logger",
    "status_label",
]


GUID_RESOURCE = "guid.txt"
"""The GUID of the build, kept in resources/ so a host can detect a mismatched modelDescription.xml
(written by :mod:`.build`; here so that checking an FMU does not import the build)."""


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of a model description (only what the master needs).

    An element of an FMI 3.0 array has its array's ``vr``, its one-based, row-major position
    ``element`` in it and the array's ``size``; a scalar has element 0 and size 1. ``type`` is the
    FMI 2.0 type name (Real, Integer, ...; :data:`~.fmi3_loader.SCENARIO_TYPE`), ``native_type``
    the FMI 3.0 one (Float64, Int32, ...; "" for an FMI 2.0 variable).
    """

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    start: object = None
    element: int = 0
    size: int = 1
    native_type: str = ""


@dataclass(frozen=True)
class FmuInfo:
    """The parts of an FMU's model description the scenario and the master use."""

    path: Path
    model_identifier: str
    guid: str
    variables: tuple[FmuVariable, ...]
    fmi_version: str = "2.0"

    def by_name(self) -> dict[str, FmuVariable]:
        """{scalar name: variable}."""
        return {v.name: v for v in self.variables}


def _unsafe_entry(name: str, mode: int) -> str | None:
    """Why a zip entry must not be extracted (None if it is safe)."""
    if stat.S_ISLNK(mode):
        return "is a symbolic link"
    posix = name.replace("\\", "/")
    if posix.startswith("/") or PureWindowsPath(name).drive:
        return "is an absolute path"
    if ".." in PurePosixPath(posix).parts:
        return "climbs out of the extraction folder ('..')"
    return None


def _check_archive(path: Path) -> list[str]:
    """The archive's entry names, after refusing entries that would escape the extraction folder and
    an archive beyond the limits on its extracted size and its modelDescription.xml's (:mod:`.limits`)."""
    try:
        with zipfile.ZipFile(path) as archive:
            infos = archive.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        raise FMUFileError(f"{path}: not an FMU (not a readable zip archive: {exc})") from None
    _check_sizes(path, infos)
    for info in infos:
        reason = _unsafe_entry(info.filename, info.external_attr >> 16)
        if reason:
            raise FMUFileError(
                f"{path}: refused before extracting: entry {info.filename!r} {reason}"
                " (an FMU's files must stay inside its folder)"
            )
    names = [info.filename for info in infos]
    if "modelDescription.xml" not in names:
        raise FMUFileError(f"{path}: not an FMU (no modelDescription.xml at the top of the archive)")
    return names


def _check_sizes(path: Path, infos: list[zipfile.ZipInfo]) -> None:
    """FMUFileError (one line) if the files would take more than MAX_FMU_BYTES once extracted, or
    modelDescription.xml more than MAX_XML_BYTES (the sizes the archive declares, which zipfile
    enforces while extracting)."""
    try:
        MAX_FMU_BYTES.check(sum(info.file_size for info in infos), f"{path}: refused before extracting")
        xml = sum(info.file_size for info in infos if info.filename == "modelDescription.xml")
        MAX_XML_BYTES.check(xml, f"{path}: modelDescription.xml refused before reading it")
    except LimitError as exc:
        raise FMUFileError(str(exc)) from None


FMI_VERSIONS = ("2.0", "3.0")
"""The FMI editions the loader accepts (co-simulation only)."""


def _model_root(path: Path) -> ElementTree.Element:
    """The root element of an FMU's modelDescription.xml (FMUFileError if it is not well-formed)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return ElementTree.fromstring(archive.read("modelDescription.xml"))
    except ElementTree.ParseError as exc:
        raise FMUFileError(f"{path}: modelDescription.xml is not well-formed XML: {exc}") from None


def fmi_version(path: str | Path) -> str | None:
    """The fmiVersion of an FMU file's model description ("2.0", "3.0", ...; None if unreadable)."""
    try:
        return _model_root(Path(path)).get("fmiVersion")
    except (OSError, KeyError, zipfile.BadZipFile, FMUFileError):
        return None


def _check_kind(path: Path) -> None:
    """Refuse anything but FMI 2.0 or 3.0 co-simulation, from the XML itself (before fmpy parses it)."""
    root = _model_root(path)
    version = root.get("fmiVersion")
    if version not in FMI_VERSIONS:
        raise FMUFileError(f"{path}: FMI version {version}; expected an FMI 2.0 or 3.0 FMU")
    if root.find("CoSimulation") is None:
        raise FMUFileError(f"{path}: a model-exchange-only FMU; expected an FMI {version} co-simulation FMU")


def read_fmu_description(path: str | Path) -> FmuInfo:
    """Check an FMU file and read its model description (FMUFileError on any problem).

    Requires an FMI 2.0 or 3.0 co-simulation FMU whose archive stays inside its
    folder (zip slip is refused before anything is extracted), with a binary
    for this platform, and, for the package's own FMUs, the GUID recorded at
    build time equal to the model description's. This is the single entry
    point for FMU file checks.
    """
    from fmpy import platform, platform_tuple, read_model_description, sharedLibraryExtension

    path = Path(path)
    if not path.is_file():
        raise FMUFileError(f"{path}: no such FMU file")
    if not zipfile.is_zipfile(path):
        raise FMUFileError(f"{path}: not an FMU (not a zip archive)")
    names = _check_archive(path)
    _check_kind(path)
    try:
        md = read_model_description(path, validate=False)
    except Exception as exc:  # fmpy raises bare exceptions for malformed archives
        raise FMUFileError(f"{path}: cannot read modelDescription.xml: {exc}") from None
    if md.fmiVersion not in FMI_VERSIONS:
        raise FMUFileError(f"{path}: FMI version {md.fmiVersion}; expected an FMI 2.0 or 3.0 FMU")
    if md.coSimulation is None:
        raise FMUFileError(f"{path}: a model-exchange-only FMU; expected an FMI 2.0 co-simulation FMU")
    identifier = md.coSimulation.modelIdentifier
    folder = platform if md.fmiVersion == "2.0" else platform_tuple
    binary = f"binaries/{folder}/{identifier}{sharedLibraryExtension}"
    if binary not in names:
        present = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        raise FMUFileError(
            f"{path}: no binary for this platform ({binary} is missing;"
            f" the FMU has binaries for: {', '.join(present) or 'none'})"
        )
    recorded = f"resources/{GUID_RESOURCE}"
    if recorded in names:
        with zipfile.ZipFile(path) as archive:
            built_guid = archive.read(recorded).decode("utf-8", "replace").strip()
        if built_guid != md.guid:
            raise FMUFileError(
                f"{path}: GUID mismatch: modelDescription.xml has {md.guid}, the FMU was built"
                f" as {built_guid} (the model description belongs to another build)"
            )
    if md.fmiVersion == "3.0":
        from .fmi3_loader import scalar_variables

        return FmuInfo(path, identifier, md.guid, scalar_variables(path, md), md.fmiVersion)
    variables = tuple(
        FmuVariable(
            name=v.name,
            vr=int(v.valueReference),
            type=v.type,
            causality=v.causality or "local",
            variability=v.variability or "continuous",
            start=v.start,
        )
        for v in md.modelVariables
    )
    return FmuInfo(path, md.coSimulation.modelIdentifier, md.guid, variables)


class LoadedFMU:
    """An instantiated FMU2Slave (or FMU3Slave, for an FMI 3.0 FMU), its log, and its extraction folder.

    ``log`` collects every message; messages with a status of at least
    ``echo_level`` (default WARNING) are also written to ``stream`` (None:
    the current ``sys.stderr``; ``echo_level`` above 5 silences the echo), except after a second
    Ctrl-C (the FMU's report of the KeyboardInterrupt raised in its code). The FMU is extracted into
    a folder of :func:`~ppc_cosim.cosim.workdir.extraction_dir`.
    """

    def __init__(
        self, info: FmuInfo, instance_name: str, stream: TextIO | None = None, echo_level: int = 1
    ) -> None:
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self.info = info
        self.instance_name = instance_name
        self.log: list[LogRecord] = []
        self.stream = stream
        self.echo_level = echo_level
        self.worst_status = 0
        self._unzip_dir = extraction_dir()  # a path pythonfmu can read (see .workdir)
        self._key, self._callbacks = fmi2_callbacks(self)
        try:
            extract(info.path, self._unzip_dir)
            self.fmu = (FMU2Slave if info.fmi_version == "2.0" else FMU3Slave)(
                guid=info.guid,
                unzipDirectory=str(self._unzip_dir),
                modelIdentifier=info.model_identifier,
                instanceName=instance_name,
            )
        except Exception as exc:
            forget(self._key)
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            raise FMUFileError(f"{info.path}: cannot load the FMU's binary: {exc}") from None
        self.runs_python = _slave_module_file(self._unzip_dir).is_file()
        """True if the binary is pythonfmu's (or pythonfmu3's): its slave is Python code that runs in this
        interpreter (it names its module in resources/slavemodule.txt)."""
        self._instantiated = False
        os.environ[STDERR_SWITCH] = "0"  # this host shows every logged message (echo and outcome)
        try:
            self._instantiate()
        except Exception:
            forget(self._key)
            self.fmu.freeLibrary()
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            call = "fmi2Instantiate" if info.fmi_version == "2.0" else "fmi3InstantiateCoSimulation"
            raise FMUFileError(
                f"{info.path}: {call} failed for instance {instance_name}"
                + (f": {' '.join(self.log[-1].message.split())}" if self.log else "")  # one line
            ) from None
        self._instantiated = True

    def _instantiate(self) -> None:
        """Instantiate with logging on (pythonfmu3's binary needs no reference-count compensation)."""
        if self.info.fmi_version == "2.0":
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
            _compensate_pythonfmu_decref(self._unzip_dir)
        else:
            from .fmi3_loader import instantiate_cosimulation

            instantiate_cosimulation(self.fmu, self._key)

    @property
    def component(self) -> int:
        """The fmi2Component (fmi3Instance) pointer, as an address (for raw calls)."""
        return self.fmu.component

    def _on_message(self, status: int, category: str, message: str) -> None:
        record = LogRecord(self.instance_name, status, category, message)
        self.log.append(record)
        if status >= self.echo_level and not _INTERRUPTS.abort:  # not what the second Ctrl-C caused
            print(str(record), file=self.stream or sys.stderr, flush=True)

    def error_message(self, since: int = 0) -> str:
        """The most informative message logged since index ``since``: the first error, else the last."""
        recent = self.log[since:]
        for record in recent:
            if record.status >= 3:
                return record.message
        return recent[-1].message if recent else "(the FMU logged no message)"

    def note_status(self, status: int) -> None:
        """Remember the worst fmi2Status (fmi3Status) this instance returned."""
        self.worst_status = max(self.worst_status, int(status))

    @property
    def failed(self) -> bool:
        """True once the instance returned fmi2Error or fmi2Fatal (or logged an error in initialisation)."""
        return self.worst_status >= 3

    @property
    def fatal(self) -> bool:
        """True once the instance returned fmi2Fatal."""
        return self.worst_status >= 4

    def close(self, terminate: bool = True) -> None:
        """End the instance as FMI 2.0 (and FMI 3.0) allows, then remove the extracted files.

        Normal or after discard: fmi2Terminate and fmi2FreeInstance. After
        fmi2Error: fmi2FreeInstance only. After fmi2Fatal no FMI function may
        be called, so the instance is left as it is (pythonfmu 0.7.0 has in
        fact already released its Python objects, and freeing it again
        crashes the process later). FMI 3.0 says the same of fmi3Terminate,
        fmi3FreeInstance, fmi3Error and fmi3Fatal.
        """
        if self._instantiated and not self.fatal:
            if terminate and not self.failed:
                try:
                    self.fmu.terminate()
                except Exception as exc:  # a failing terminate must not hide the run's result
                    self.note_status(getattr(exc, "status", 3))
            if not self.fatal:
                with contextlib.suppress(Exception):
                    self.fmu.freeInstance()
        self._instantiated = False
        forget(self._key)
        shutil.rmtree(self._unzip_dir, ignore_errors=True)


def hold_stolen_reference(obj: object) -> None:
    """Add one reference to ``obj`` that no object owns (Py_IncRef), for one that was stolen.

    Not a list of keep-alive references: the garbage collector would count those as
    references between collectable objects, and at interpreter exit it freed the
    globals before their module was cleared (a crash in Py_Finalize).
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


def _slave_module_file(unzip_dir: Path) -> Path:
    """Where a pythonfmu (pythonfmu3) FMU names its slave's module; FMUs of other tools have none."""
    return unzip_dir / "resources" / "slavemodule.txt"


def _compensate_pythonfmu_decref(unzip_dir: Path) -> None:
    """Work around a reference-count bug of pythonfmu 0.7.0's binary (in-process Python hosts).

    Its fmi2Instantiate (``findClass``) calls Py_DECREF on the borrowed
    ``PyModule_GetDict`` of the slave module, so every instantiation takes
    one reference from that module's ``__dict__``; after two or three
    instantiations in one process the dict is freed while the module still
    uses it, and the process crashes (segfault or "module ... has no
    attribute ..."). Holding one extra reference per instantiation restores
    the balance (:func:`hold_stolen_reference`). The package's own FMUs
    balance it themselves (their entry module, see build.py); FMUs that are
    not pythonfmu's have no slavemodule.txt.
    """
    marker = _slave_module_file(unzip_dir)
    if not marker.is_file():
        return
    module = sys.modules.get(marker.read_text(encoding="utf-8").strip())
    if module is not None and ENTRY_MARKER not in module.__dict__:
        hold_stolen_reference(module.__dict__)


def open_fmu(
    path: str | Path, instance_name: str, stream: TextIO | None = None, echo_level: int = 1
) -> LoadedFMU:
    """Check, extract and instantiate one FMU file with logging on; see :class:`LoadedFMU`."""
    return LoadedFMU(read_fmu_description(path), instance_name, stream=stream, echo_level=echo_level)
