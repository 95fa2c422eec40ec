"""Writes the CSV samples of this folder from one ppc-cosim run CSV, each as another tool writes it.

    python tests/compare/data/make_samples.py RUN.csv

RUN.csv was results of `ppc-cosim run scenarios/paper.toml --master jacobi --engine fmpy --stop 2`
(PPC_STSMC.csv); rows 0 to 40 (t = 0 to 0.04 s) are kept. README.md here names, for every
sample, the tool it imitates and the source its format was checked against. Only the standard
library and pandas are used: nothing of ppc_cosim, whose reader the samples test.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).parent
ROWS = 41
Q = [f"q[{i}]" for i in (1, 2, 3)]
DQ = [f"dq[{i}]" for i in (1, 2, 3)]
TAU = [f"tau[{i}]" for i in (1, 2, 3)]


def g6(x: float) -> str:
    """C++ ostream's default (precision 6, %g), as libcosim's file observer writes numbers."""
    return f"{x:g}"


def write(name: str, lines: list[str]) -> None:
    (HERE / name).write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(run_csv: str) -> None:
    frame = pd.read_csv(run_csv).iloc[:ROWS]
    t = frame["time"].tolist()
    plant = {v: frame[f"plant.{v}"].tolist() for v in Q + DQ}
    tau = {v: frame[f"controller.{v}"].tolist() for v in TAU}
    rows = range(len(t))

    ours = ["time", *(f"plant.{v}" for v in Q + DQ), *(f"controller.{v}" for v in TAU)]
    write(
        "ppc_cosim.csv",
        [",".join(ours)]
        + [
            ",".join(repr(x) for x in [t[k], *(plant[v][k] for v in Q + DQ), *(tau[v][k] for v in TAU)])
            for k in rows
        ],
    )

    write(
        "fmpy_Manipulator.csv",
        [",".join(f'"{n}"' for n in ["time", *Q, *DQ])]
        + [",".join(f"{x:.16g}" for x in [t[k], *(plant[v][k] for v in Q + DQ)]) for k in rows],
    )

    oms = ["time", *(f"model.root.plant.{v}" for v in Q + DQ), *(f"model.root.controller.{v}" for v in TAU)]
    write(
        "omsimulator.csv",
        ['"sep=,"', ", ".join(f'"{n}"' for n in oms)]
        + [
            ", ".join(f"{x:.12g}" for x in [t[k], *(plant[v][k] for v in Q + DQ), *(tau[v][k] for v in TAU)])
            for k in rows
        ],
    )

    plant_cols = [f"{v} [{i} real output]" for i, v in enumerate(Q + DQ)]
    plant_cols += [f"{v} [{6 + i} real input]" for i, v in enumerate(TAU)] + [
        "integrator [20 string parameter]"
    ]
    held = {v: [0.0, *tau[v][:-1]] for v in TAU}
    write(
        "plant_20240101_120000_000001.csv",
        ["Time,StepCount," + ",".join(plant_cols)]
        + [
            ",".join(
                [
                    g6(t[k]),
                    str(k),
                    *(g6(plant[v][k]) for v in Q + DQ),
                    *(g6(held[v][k]) for v in TAU),
                    "euler",
                ]
            )
            for k in rows
        ],
    )
    controller_cols = [f"{v} [{i} real output]" for i, v in enumerate(TAU)]
    controller_cols += [f"{v} [{3 + i} real input]" for i, v in enumerate(Q)]
    write(
        "controller_20240101_120000_000001.csv",
        ["Time,StepCount," + ",".join(controller_cols)]
        + [
            ",".join([g6(t[k]), str(k), *(g6(tau[v][k]) for v in TAU), *(g6(plant[v][k]) for v in Q)])
            for k in rows
        ],
    )

    ecos = [f"controller::{v}[REAL]" for v in TAU] + [f"plant::{v}[REAL]" for v in DQ + Q]
    write(
        "ecos.csv",
        [", ".join(["iterations", "time", *ecos])]
        + [
            ", ".join(
                [str(k), g6(t[k]), *(f"{tau[v][k]:f}" for v in TAU), *(f"{plant[v][k]:f}" for v in DQ + Q)]
            )
            for k in rows
        ],
    )

    half = list(rows)[::2]
    sdi = [",".join(["time", *Q, "time", *TAU])]
    sdi.append(",".join(["", *["Unit: rad"] * 3, "", *["Unit: N*m"] * 3]))
    sdi.append(",".join(["", *["Interp: linear"] * 3, "", *["Interp: linear"] * 3]))
    for j, k in enumerate(rows):
        right = [repr(t[half[j]]), *(repr(tau[v][half[j]]) for v in TAU)] if j < len(half) else [""] * 4
        sdi.append(",".join([repr(t[k]), *(repr(plant[v][k]) for v in Q), *right]))
    write("simulink_sdi.csv", sdi)

    event = 20
    xc = [",".join(f'"{n}"' for n in ["time", *Q])]
    for k in rows:
        line = ",".join(f"{x:.17g}" for x in [t[k], *(plant[v][k] for v in Q)])
        xc.extend([line, line] if k == event else [line])
    write("Manipulator_out.csv", xc)


if __name__ == "__main__":
    main(sys.argv[1])
