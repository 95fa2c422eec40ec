"""The entry module ``ppc-cosim build`` puts in every FMU (``resources/<script>_entry.py``).

pythonfmu imports the module named in ``resources/slavemodule.txt``; the build
names this one, which does what pythonfmu 0.7.0 leaves undone before it
imports the FMU's class from its script (the text of :data:`ENTRY_TEMPLATE`
explains each step): it makes libpython global for hosts that dlopen with
``RTLD_LOCAL``, balances the reference pythonfmu's ``findClass`` steals, puts a
portable FMU's vendored packages on ``sys.path`` (and checks a host's own
numpy against them), and turns a failed import into one line on stderr naming
what is missing and the fix, whatever the host's ``loggingOn`` says.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import metadata

__all__ = [
    "ENTRY_MARKER",
    "ENTRY_TEMPLATE",
    "LIBPYTHON_GLOBAL",
    "SAY",
    "THIS_PYTHON",
    "EntryFacts",
    "entry_text",
]

ENTRY_MARKER = "_EXECUTIONS"
"""Name the entry modules define in their globals: they balance pythonfmu themselves."""

_HEAD = '''\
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

A portable FMU (ppc-cosim build --portable) carries the packages it imports
under resources/site-packages; VENDORED lists the sys.path entries there,
put first on sys.path when this is the CPython the FMU was built with. A
numpy the host imported already is the one used: if it is older than
NUMPY_MINIMUM (the vendored distributions' requirement) one line says so,
at the first instantiation, or as the reason if the import fails.

If the import fails, one line naming what is missing and the fix goes to
stderr whatever the host's loggingOn says, and, raised again as the
exception, to the host's logger through pythonfmu (when logging is on).
"""

VENDORED = {vendored!r}
PYTHON = {python!r}
NUMPY_MINIMUM = {numpy_minimum!r}
INSTALL = {install!r}


'''
"""The entry module's docstring and constants."""

LIBPYTHON_GLOBAL = """\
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


"""
"""``_make_libpython_global()``: re-open the mapped libpython with RTLD_GLOBAL (format template)."""

_BALANCE = """\
def _balance_pythonfmu_decref():
    executions = globals().get("{marker}", 0)
    globals()["{marker}"] = executions + 1
    if executions:  # a findClass execution: pythonfmu releases one reference it never took
        import ctypes

        ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


"""
"""``_balance_pythonfmu_decref()``: one reference per findClass execution (pythonfmu 0.7.0)."""

THIS_PYTHON = """\
def _this_python():
    import sys

    return "CPython %d.%d.%d (%s)" % (*sys.version_info[:3], sys.prefix)


"""
"""``_this_python()``: the running CPython, for messages (format template)."""

_VENDORED = '''\
def _use_vendored_packages():
    """Put the vendored packages first on sys.path; a line about the host's numpy if it is too old."""
    import os
    import sys

    if not VENDORED or tuple(sys.version_info[:2]) != PYTHON:
        return ""
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "site-packages")
    for entry in reversed(VENDORED):
        path = os.path.normpath(os.path.join(root, entry))
        if path not in sys.path:
            sys.path.insert(0, path)
    numpy = sys.modules.get("numpy")
    if numpy is None or os.path.abspath(numpy.__file__).startswith(root + os.sep):
        return ""
    version = numpy.__version__
    parts = tuple(int("".join(c for c in p if c.isdigit()) or 0) for p in version.split(".")[:2])
    if parts >= NUMPY_MINIMUM:
        return ""
    wanted = ".".join(map(str, NUMPY_MINIMUM))
    return (
        "the host's numpy %s (%s) is the one used and is older than numpy %s, which this FMU's pinocchio"
        " requires; fix: upgrade the host's numpy (pip install 'numpy>=%s') or use the regular FMUs"
        % (version, os.path.dirname(numpy.__file__), wanted, wanted)
    )


'''
"""``_use_vendored_packages()``: a portable FMU's sys.path and numpy check."""

SAY = """\
def _say(text):
    import sys

    line = " ".join(("{model} FMU: " + text).split())
    try:
        sys.stderr.write(line + "\\n")
        sys.stderr.flush()
    except Exception:
        pass
    return line


"""
"""``_say(text)``: one line on stderr, prefixed with the model's name (format template)."""

_TAIL = """\
def _failure(error, conflict):
    import sys

    if isinstance(error, ModuleNotFoundError) and error.name:
        reason = "no module named %r in %s" % (error.name, _this_python())
    else:
        reason = "%s: %s (in %s)" % (type(error).__name__, error, _this_python())
    if conflict:
        fix = conflict
    elif tuple(sys.version_info[:2]) != PYTHON:
        fix = "fix: run it with CPython %d.%d, the Python it was built with" % PYTHON
    elif VENDORED:
        fix = "fix: this portable FMU carries numpy and pin, not the C/C++ runtime: install the library named"
    else:
        fix = "fix: install numpy and pin in that Python (pip install %s)" % INSTALL
        fix += " or build the FMUs with ppc-cosim build --portable"
    return ImportError(_say("instantiation failed: %s; %s" % (reason, fix)))


_make_libpython_global()
_balance_pythonfmu_decref()
_conflict = ""
try:
    _conflict = _use_vendored_packages()
    from {module} import {cls}  # noqa: E402, F401
except Exception as _error:
    raise _failure(_error, _conflict) from None
if _conflict and globals()["{marker}"] == 1:
    _say("warning: " + _conflict)
"""
"""``_failure`` and the module's code: import the FMU's class, or report why not."""

ENTRY_TEMPLATE = _HEAD + LIBPYTHON_GLOBAL + _BALANCE + THIS_PYTHON + _VENDORED + SAY + _TAIL
"""Text of ``resources/<script>_entry.py`` (formatted by :func:`entry_text`)."""


@dataclass(frozen=True)
class EntryFacts:
    """What a portable FMU's entry module needs: its vendored sys.path entries and numpy's lower bound."""

    vendored: tuple[str, ...] = ()
    numpy_minimum: tuple[int, ...] = ()


def _install_hint() -> str:
    """The pip arguments that install what the FMU side imports: numpy and the build's pin."""
    try:
        return f"numpy pin=={metadata.version('pin')}"
    except metadata.PackageNotFoundError:
        return "numpy pin"


def entry_text(model: str, module: str, cls: str, facts: EntryFacts | None = None) -> str:
    """The entry module of the FMU ``model`` whose class ``cls`` is defined in the script ``module``."""
    facts = facts or EntryFacts()
    return ENTRY_TEMPLATE.format(
        model=model,
        module=module,
        cls=cls,
        marker=ENTRY_MARKER,
        vendored=facts.vendored,
        python=tuple(sys.version_info[:2]),
        numpy_minimum=facts.numpy_minimum,
        install=_install_hint(),
    )
