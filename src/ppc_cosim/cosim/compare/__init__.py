"""Signal-by-signal comparison of result CSVs: ours against ours, and against other tools'.

``ppc-cosim compare A.csv B.csv [C.csv ...]`` (src/ppc_cosim/cli/compare.py) reads each file
(:mod:`.reader`: ppc-cosim's, FMPy's, OMSimulator's, libcosim's, the Simulation Data
Inspector's and the FMI cross-check's CSVs), pairs the signals by normalised name
(:mod:`.names`, :mod:`.matching`), puts each compared signal on the reference's time grid
(:mod:`.grids`), checks it against a tolerance band with an optional tube in time
(:mod:`.tolerance`) and reports per signal (:mod:`.comparison`, :mod:`.report`,
:mod:`.figures`). Two result folders' settings are compared from their provenance.toml files
(:mod:`.settings`). The rules are in docs/comparing.md.
"""

from __future__ import annotations

from .comparison import FileComparison, Settings, SignalComparison, compare_results
from .matching import Matching, Pair, match_signals, parse_maps
from .names import Pattern, components, normalise
from .reader import ResultFile, Signal, read_result
from .report import format_comparison, summary_line, write_table
from .settings import format_settings, settings_differences
from .tolerance import DEFAULT_ATOL, DEFAULT_RTOL, ToleranceRules, parse_rules

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "FileComparison",
    "Matching",
    "Pair",
    "Pattern",
    "ResultFile",
    "Settings",
    "Signal",
    "SignalComparison",
    "ToleranceRules",
    "compare_results",
    "components",
    "format_comparison",
    "format_settings",
    "match_signals",
    "normalise",
    "parse_maps",
    "parse_rules",
    "read_result",
    "settings_differences",
    "summary_line",
    "write_table",
]
