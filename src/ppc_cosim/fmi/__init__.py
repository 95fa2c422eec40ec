"""FMI plumbing shared by every FMU of the package (pythonfmu adapters).

The models themselves (plant, reference, control laws) live in plain Python
modules; the slaves here only map scalar FMI variables to numpy arrays and
back, validate start values at initialisation and turn the package's errors
into FMI statuses with a one-line log message.
"""
