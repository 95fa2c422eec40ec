"""Subcommands of ``ppc-cosim``: one module per subcommand.

Each module defines ``NAME`` (the subcommand), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``. :mod:`ppc_cosim.cli`
discovers them, so adding a subcommand touches no shared file.
"""
