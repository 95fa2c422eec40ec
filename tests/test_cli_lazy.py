"""The command line imports only the subcommand it runs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import ppc_cosim.cli
from ppc_cosim.cli import make_parser

CLI_DIR = Path(ppc_cosim.cli.__file__).parent
SUBCOMMANDS = sorted(p.stem.replace("_", "-") for p in CLI_DIR.glob("*.py") if not p.stem.startswith("_"))
"""Every subcommand, from the package's files (one module per subcommand)."""


def _choices(parser) -> list[str]:
    (action,) = [a for a in parser._actions if a.dest == "command"]
    return sorted(action.choices)


def test_the_full_parser_has_every_subcommand():
    """Without a subcommand (help, errors) the parser offers every module of the cli package."""
    assert _choices(make_parser()) == SUBCOMMANDS


def test_a_named_subcommand_gets_a_parser_with_only_that_one():
    """make_parser('export-ssp') offers export-ssp alone; an unknown name gets the full parser."""
    assert _choices(make_parser("export-ssp")) == ["export-ssp"]
    assert _choices(make_parser("no-such-command")) == SUBCOMMANDS


def test_run_imports_no_other_subcommand_module():
    """`ppc-cosim run --help` in a fresh interpreter leaves ppc_cosim.cli.run the only subcommand module (the
    private helpers, cli/_*.py, are shared option code)."""
    code = (
        "import sys\nfrom ppc_cosim.cli import main\ntry:\n    main(['run', '--help'])\nexcept SystemExit:\n"
        "    pass\nprint(sorted(m for m in sys.modules if m.startswith('ppc_cosim.cli.') and '._' not in m))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "['ppc_cosim.cli.run']"
