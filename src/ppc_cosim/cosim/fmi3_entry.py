"""The module ``ppc-cosim build --fmi 3`` writes for each FMI 3.0 FMU (``resources/<script>_fmi3.py``).

pythonfmu3 builds the FMU from this module and imports it at every
instantiation (it is named in ``resources/slavemodule.txt``). It binds the
FMU's script class (plant_fmu/, controller_fmu/, shipped beside it) to the
FMI 3.0 base (:func:`ppc_cosim.fmi3.bases.fmi3_edition`), so both editions
run the same script. Its text (:data:`FMI3_ENTRY_TEMPLATE`) says what else it does.
It defines :data:`~ppc_cosim.cosim.fmu_entry.ENTRY_MARKER`, as the FMI 2.0 entry
modules do, so that a host's balancing of pythonfmu 0.7.0's stolen references
(:mod:`ppc_cosim.cosim.fmu_loader`) leaves it alone: pythonfmu3 steals none.
"""

from __future__ import annotations

import sys

from .fmu_entry import ENTRY_MARKER, LIBPYTHON_GLOBAL, SAY, THIS_PYTHON, _install_hint

__all__ = ["FMI3_ENTRY_SUFFIX", "FMI3_ENTRY_TEMPLATE", "fmi3_entry_text"]

FMI3_ENTRY_SUFFIX = "_fmi3"
"""Appended to the script's module name: the FMI 3.0 module names differ from the FMI 2.0 ones."""

_HEAD = '''\
"""FMI 3.0 module of the {model} FMU, written by ppc-cosim build --fmi 3 (docs/fmi3.md).

pythonfmu3 imports this module, named in slavemodule.txt, and instantiates
the class {model} defined last. It is {cls} of {module}.py, the script
of the FMI 2.0 FMU too, bound to the FMI 3.0 base (ppc_cosim.fmi3.bases).

Before the import, libpython is made global, for C hosts that dlopen the
FMU with RTLD_LOCAL (Python's extension modules take its symbols from the
global scope: docs/fmi3.md).

An import failure is never raised from here: pythonfmu3 0.3.4 prints and
clears the error, then reads the class from the module it did not get (a
segfault). Instead one line naming what is missing and the fix goes to
stderr, and {model} raises it when instantiated, which pythonfmu3 reports
to the host's logger and answers with a NULL instance.
"""

PYTHON = {python!r}
INSTALL = {install!r}
{marker} = 0  # pythonfmu3 takes no reference it does not own: hosts must not balance this module


'''

_TAIL = '''\
def _failure(error):
    import sys

    if isinstance(error, ModuleNotFoundError) and error.name:
        reason = "no module named %r in %s" % (error.name, _this_python())
    else:
        reason = "%s: %s (in %s)" % (type(error).__name__, error, _this_python())
    if not isinstance(error, ImportError):
        return _say("instantiation failed: %s" % reason)
    if tuple(sys.version_info[:2]) != PYTHON:
        fix = "fix: run it with CPython %d.%d, the Python it was built with" % PYTHON
    else:
        fix = "fix: install numpy and pin in that Python (pip install %s)" % INSTALL
        fix += " or, in a C host, set PYTHONHOME and PYTHONPATH to a Python that has them"
    return _say("instantiation failed: %s; %s" % (reason, fix))


class _Unavailable:
    """Stands for the FMU's class when it could not be imported: instantiating it fails cleanly."""

    failure = ""

    def __init__(self, **kwargs):
        raise ImportError(self.failure)


_make_libpython_global()
try:
    from pythonfmu3 import Fmi3Slave
    from ppc_cosim.fmi3.bases import fmi3_edition
    from {module} import {cls} as _Script

    _Edition = fmi3_edition(_Script)
except Exception as _error:
    _Unavailable.failure = _failure(_error)
    _Edition, Fmi3Slave = _Unavailable, object


class {model}(_Edition, Fmi3Slave):
    """The FMI 3.0 slave of the {model} FMU: {cls} of {module}.py on ppc_cosim.fmi3."""
'''

FMI3_ENTRY_TEMPLATE = _HEAD + LIBPYTHON_GLOBAL + THIS_PYTHON + SAY + _TAIL
"""Text of ``resources/<script>_fmi3.py`` (formatted by :func:`fmi3_entry_text`)."""


def fmi3_entry_text(model: str, module: str, cls: str) -> str:
    """The FMI 3.0 module of the FMU ``model`` whose class ``cls`` is defined in the script ``module``."""
    return FMI3_ENTRY_TEMPLATE.format(
        model=model,
        module=module,
        cls=cls,
        marker=ENTRY_MARKER,
        python=tuple(sys.version_info[:2]),
        install=_install_hint(),
    )
