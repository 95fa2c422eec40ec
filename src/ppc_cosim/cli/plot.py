"""``ppc-cosim plot DIR``: draw the figures of a result folder again, from its run CSVs.

DIR is a folder written by ``ppc-cosim run`` or ``paper``: its runs are the completed ones of
summary.csv, in its order (else every NAME.csv but summary.csv and NAME.failed.csv), and the roles
and envelope those of its provenance.toml (else plant, reference, controller and the paper's
envelope). The figures go to --out (default DIR/figures) in --figure-format at --dpi; the same
files as the run drew with the same options (docs/figures.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._options import add_figure_options, figure_options

if TYPE_CHECKING:
    import pandas as pd

    from ..cosim.scenario import MetricsSpec

NAME = "plot"
HELP = "draw the figures of a result folder again from its run CSVs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", metavar="DIR", help="a result folder (written by ppc-cosim run or paper)")
    parser.add_argument("--out", metavar="DIR", help="where the figures go (default: DIR/figures)")
    add_figure_options(parser)


def run(args: argparse.Namespace) -> int:
    from ..cosim.figures import make_figures

    folder = Path(args.folder)
    options = figure_options(args)
    frames = read_runs(folder)
    spec = folder_metrics(folder)
    out = Path(args.out) if args.out else folder / "figures"
    drawn = make_figures(frames, out, spec, options)
    if not drawn:
        from ..errors import PpcCosimError

        raise PpcCosimError(
            f"{folder}: no figure to draw: the run CSVs have no {spec.plant}.q, {spec.reference}.q_ref, "
            f"{spec.reference}.ee_ref or {spec.controller}.tau columns"
        )
    print(f"{len(drawn)} figure file(s) of {len(frames)} run(s) into {out}")
    return 0


def run_csvs(folder: Path) -> list[Path]:
    """The completed run CSVs of ``folder``: summary.csv's ok runs in its order, else every NAME.csv."""
    from ..cosim.results import read_summary
    from ..errors import PpcCosimError

    if not folder.is_dir():
        raise PpcCosimError(f"{folder}: no such result folder")
    summary = folder / "summary.csv"
    if summary.is_file():
        names = [str(row["run"]) for row in read_summary(summary) if row.get("status") == "ok"]
        paths = [folder / f"{name}.csv" for name in names if (folder / f"{name}.csv").is_file()]
    else:
        paths = [
            p for p in sorted(folder.glob("*.csv")) if p.name != "summary.csv" and ".failed." not in p.name
        ]
    if not paths:
        raise PpcCosimError(
            f"{folder}: no completed run CSV (NAME.csv); expected a folder written by ppc-cosim run or paper"
        )
    return paths


def read_runs(folder: Path) -> dict[str, pd.DataFrame]:
    """{run name: its CSV} of the folder; PpcCosimError (one line) for a CSV that is not a run CSV."""
    from ..cosim.results import read_run_csv
    from ..errors import PpcCosimError

    frames = {}
    for path in run_csvs(folder):
        frame = read_run_csv(path)
        odd = next((c for c in frame.columns if c != "time" and "." not in str(c)), None)
        if odd is not None:
            raise PpcCosimError(
                f"{path}: column {odd!r} is not instance.variable; expected a ppc-cosim run CSV"
            )
        frames[path.stem] = frame
    return frames


def folder_metrics(folder: Path) -> MetricsSpec:
    """The metrics roles and envelope of the folder's first run in provenance.toml, else the defaults
    (plant, reference, controller; the paper's envelope)."""
    from ..cosim.provenance import read_provenance
    from ..cosim.scenario import MetricsSpec

    provenance: dict[str, Any] = read_provenance(folder) or {}
    runs: dict[str, Any] = provenance.get("runs", {})
    first: dict[str, Any] = next(iter(runs.values()), {})
    recorded: dict[str, Any] = first.get("metrics", {})
    if not recorded:
        return MetricsSpec(plant="plant", reference="reference", controller="controller")
    known = MetricsSpec.__dataclass_fields__
    values: dict[str, Any] = {"psi0": None}  # a run without psi0 has none in the file
    values.update((k, tuple(v) if isinstance(v, list) else v) for k, v in recorded.items() if k in known)
    return MetricsSpec(**values)
