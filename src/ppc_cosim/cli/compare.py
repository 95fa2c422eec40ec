"""``ppc-cosim compare``: result CSVs signal by signal, or result folders side by side.

``compare A.csv B.csv [C.csv ...]`` compares every signal of B (then C, ...) with the same
signal of the reference A, within |b - a| <= atol + rtol |a| and a tube in time, and exits 0
when every compared signal is within tolerance, 1 when one is not. The files may come from
other tools (FMPy, OMSimulator, libcosim, Simulink's Simulation Data Inspector, the FMI
cross-check); docs/comparing.md gives the matching rules, the tolerance and the tube.

``compare DIR [DIR ...]`` prints the summaries of result folders side by side (DIR/summary.csv,
or the metrics computed from the run CSVs with the default roles plant, reference, controller
and the paper's envelope); with two folders or more it also compares, signal by signal, the
runs of the same name with those of the first folder, and shows where their settings differ (from
each folder's provenance.toml).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..cosim.compare import FileComparison, ResultFile, Settings

NAME = "compare"
HELP = "compare result CSVs signal by signal within tolerances, or result folders side by side"

DEFAULT_METRICS = (
    "rms_x",
    "rms_y",
    "rms_z",
    "max_abs_e_after_transient",
    "envelope_violations",
    "envelope_worst_margin",
    "convergence_time_s",
    "max_abs_tau",
    "chattering",
    "status",
)


_REPEATABLE = (
    (
        "--atol",
        "[PATTERN=]VALUE",
        "absolute tolerance, for every signal or those matching PATTERN (default 1e-9)",
    ),
    ("--rtol", "[PATTERN=]VALUE", "relative tolerance, 0 <= rtol < 1, likewise (default 1e-5)"),
    (
        "--map",
        "OLD=NEW",
        "take the compared files' signal OLD as the reference's NEW (* and ? are wildcards)",
    ),
    ("--signals", "PATTERN", "compare only the signals matching PATTERN (* and ? are wildcards)"),
)
"""The options that may be given more than once: (flag, metavar, help)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ._options import add_figure_options

    parser.add_argument(
        "paths",
        nargs="+",
        metavar="PATH",
        help="CSV files, the first being the reference; or result folders (with summary.csv or run CSVs)",
    )
    parser.add_argument(
        "--metrics",
        default=",".join(DEFAULT_METRICS),
        help="folders: comma-separated summary.csv columns to show (default: %(default)s)",
    )
    signals = parser.add_argument_group(
        "signal by signal", "--atol, --rtol, --map and --signals may be repeated"
    )
    for flag, metavar, text in _REPEATABLE:
        signals.add_argument(flag, action="append", metavar=metavar, help=text)
    signals.add_argument(
        "--tube-dt", default="auto", metavar="SECONDS",
        help="half-width of the tube in time (s); 'auto' (default): none when the files share their sample "
        "times, else the coarser file's step",
    )  # fmt: skip
    signals.add_argument(
        "--figure", metavar="DIR", help="draw an overlay and a difference plot per failing signal"
    )
    signals.add_argument("--figure-all", action="store_true", help="with --figure: draw every signal")
    signals.add_argument("--csv", metavar="FILE", help="write the per-signal table to FILE")
    signals.add_argument(
        "--failing-only", action="store_true", help="list only the signals outside tolerance"
    )
    add_figure_options(parser)  # how --figure's drawings are written


def load_dir(folder: Path) -> list[dict]:
    """The summary rows of one result folder."""
    from ..cosim.results import read_run_csv, read_summary, summary_row
    from ..cosim.scenario import MetricsSpec
    from ..errors import PpcCosimError

    if not folder.is_dir():
        raise PpcCosimError(f"{folder}: no such result folder")
    summary = folder / "summary.csv"
    if summary.is_file():
        return read_summary(summary)
    runs = _run_csvs(folder)
    if not runs:
        raise PpcCosimError(f"{folder}: neither summary.csv nor run CSVs; expected a ppc-cosim result folder")
    spec = MetricsSpec(plant="plant", reference="reference", controller="controller")
    rows = []
    for path in runs.values():
        frame = read_run_csv(path)
        rows.append(summary_row(path.stem, "ok", "", {c: frame[c].to_numpy() for c in frame.columns}, spec))
    return rows


def _run_csvs(folder: Path) -> dict[str, Path]:
    """The completed run CSVs of a result folder, by run name."""
    paths = sorted(folder.glob("*.csv"))
    return {p.stem: p for p in paths if p.name != "summary.csv" and not p.name.endswith(".failed.csv")}


def _settings(args: argparse.Namespace) -> Settings:
    from ..cosim.compare import DEFAULT_ATOL, DEFAULT_RTOL, Pattern, Settings, parse_maps, parse_rules
    from ..errors import PpcCosimError

    tube = None
    if args.tube_dt != "auto":
        try:
            tube = float(args.tube_dt)
        except ValueError:
            tube = -1.0
        if not tube >= 0:
            raise PpcCosimError(f"--tube-dt {args.tube_dt!r}: expected a time >= 0 in seconds, or auto")
    return Settings(
        atol=parse_rules("--atol", args.atol, DEFAULT_ATOL, None),
        rtol=parse_rules("--rtol", args.rtol, DEFAULT_RTOL, 1.0),
        tube=tube,
        maps=parse_maps(args.map),
        selection=[Pattern(p) for p in args.signals or ()],
        keep_traces=bool(args.figure),
    )


def _some(names: list[str], count: int = 4) -> str:
    return ", ".join(names[:count]) + (", ..." if len(names) > count else "") if names else "no signal"


def _compare(
    reference_path: Path, other_path: Path, settings: Settings, cache: dict[Path, ResultFile]
) -> FileComparison:
    from ..cosim.compare import compare_results, read_result
    from ..errors import PpcCosimError

    for path in (reference_path, other_path):
        if path not in cache:
            cache[path] = read_result(path)
    reference, other = cache[reference_path], cache[other_path]
    comparison = compare_results(reference, other, settings)
    if not comparison.matching.pairs:
        if settings.selection:
            patterns = " ".join(p.text for p in settings.selection)
            raise PpcCosimError(
                f"no matched signal of {other.path} and {reference.path} fits --signals {patterns}"
            )
        raise PpcCosimError(
            f"no common signal in {reference.path} ({_some(list(reference.signals))}) and "
            f"{other.path} ({_some(list(other.signals))}); pair them with --map OLD=NEW"
        )
    return comparison


def _report(comparisons: list[FileComparison], args: argparse.Namespace) -> int:
    from ..cosim.compare import format_comparison, write_table
    from ..cosim.compare.figures import draw_figures
    from ._options import figure_options

    for comparison in comparisons:
        print(format_comparison(comparison, only_failing=args.failing_only))
    if args.csv:
        print(f"per-signal table: {write_table(args.csv, comparisons)}")
    if args.figure:
        drawn = draw_figures(args.figure, comparisons, args.figure_all, figure_options(args))
        print(f"figures: {len(drawn)} in {args.figure}")
    agreeing = sum(c.ok for c in comparisons)
    if len(comparisons) > 1:
        print(f"overall: {agreeing} of {len(comparisons)} comparisons within tolerance")
    return 0 if agreeing == len(comparisons) else 1


def _run_files(args: argparse.Namespace, paths: list[Path]) -> int:
    from ..errors import PpcCosimError

    if len(paths) < 2:
        raise PpcCosimError(f"{paths[0]}: one CSV file; expected two or more (the first is the reference)")
    settings = _settings(args)
    cache: dict[Path, ResultFile] = {}
    comparisons = [_compare(paths[0], other, settings, cache) for other in paths[1:]]
    return _report(comparisons, args)


def _run_folders(args: argparse.Namespace, folders: list[Path]) -> int:
    from ..cosim.results import SUMMARY_COLUMNS, format_comparison
    from ..errors import PpcCosimError

    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
    unknown = [m for m in metrics if m not in SUMMARY_COLUMNS]
    if unknown:
        raise PpcCosimError(
            f"--metrics: unknown column(s) {', '.join(unknown)}; "
            f"expected some of {', '.join(SUMMARY_COLUMNS)}"
        )
    summaries = {str(folder): load_dir(folder) for folder in folders}
    print(format_comparison(summaries, metrics))
    if len(folders) < 2:
        return 0
    from ..cosim.compare import format_settings

    print()
    print(format_settings(folders))
    settings = _settings(args)
    cache: dict[Path, ResultFile] = {}
    first = _run_csvs(folders[0])
    pairs = [
        (first[name], path)
        for folder in folders[1:]
        for name, path in _run_csvs(folder).items()
        if name in first
    ]
    if not pairs:
        print(f"signals: no run of the same name in {folders[0]} and the other folders to compare")
        return 0
    print()
    return _report([_compare(reference, other, settings, cache) for reference, other in pairs], args)


def run(args: argparse.Namespace) -> int:
    from ..errors import PpcCosimError
    from ._options import figure_options

    figure_options(args)  # a bad --figure-format or --dpi is refused before anything is read
    paths = [Path(p) for p in args.paths]
    folders = [p.is_dir() for p in paths]
    if all(folders):
        return _run_folders(args, paths)
    if any(folders):
        raise PpcCosimError("compare takes either CSV files or result folders, not both")
    return _run_files(args, paths)
