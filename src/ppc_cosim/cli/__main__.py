"""``python -m ppc_cosim.cli``: the same as the ``ppc-cosim`` command."""

import sys

from . import main

sys.exit(main())
