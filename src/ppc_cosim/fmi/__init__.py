"""FMI plumbing shared by every FMU of the package (pythonfmu adapters).

The models themselves (plant, reference, control laws) live in plain Python
modules; the slaves here only map scalar FMI variables to numpy arrays and
back, validate start values at initialisation and turn the package's errors
into FMI statuses with a one-line log message.
"""

STDERR_SWITCH = "PPC_COSIM_FMU_STDERR"
"""Environment variable: ``0`` stops the FMUs' one-line copy of a failure on stderr.

pythonfmu drops log messages when a host instantiates with loggingOn = false, so a failure is
also written to stderr; a host that shows every logged message (ppc-cosim's own) sets it to 0.
"""
