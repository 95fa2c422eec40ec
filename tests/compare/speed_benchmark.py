"""Speed of ``ppc-cosim compare`` (a benchmark, not a test: pytest does not collect this file).

    python tests/compare/speed_benchmark.py [--rows-big 1000000]

Writes, into a temporary folder, two 20 s runs at 1 ms with 40 signal columns (20001 rows,
Python's repr numbers as ppc-cosim writes them; the second a t += h clock, so it is interpolated)
and a 10^6-row file of the same columns, then times reading and comparing them in this process
and the whole command in a fresh interpreter (start-up and imports included).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def write_run(path: Path, rows: int, columns: int, drift: bool, seed: int) -> None:
    rng = np.random.default_rng(seed)
    step = 0.001
    t = np.arange(rows) * step
    if drift:
        t = np.cumsum(np.full(rows, step)) - step
    values = np.cumsum(rng.normal(scale=1e-3, size=(rows, columns)), axis=0)
    names = ["time"] + [f"inst{c // 10}.x[{c % 10 + 1}]" for c in range(columns)]
    with path.open("w", encoding="utf-8") as stream:
        stream.write(",".join(names) + "\n")
        table = np.column_stack([t, values]).tolist()
        stream.write("\n".join(",".join(map(repr, row)) for row in table) + "\n")


def best_of(repeats: int, action) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows-big", type=int, default=1_000_000)
    args = parser.parse_args()
    from ppc_cosim.cosim.compare import compare_results, read_result

    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        a, b, big = root / "a.csv", root / "b.csv", root / "big.csv"
        write_run(a, 20001, 40, drift=False, seed=1)
        write_run(b, 20001, 40, drift=True, seed=1)
        write_run(big, args.rows_big, 40, drift=False, seed=2)
        read_a = best_of(5, lambda: read_result(a))
        ra, rb = read_result(a), read_result(b)
        compare = best_of(5, lambda: compare_results(ra, rb))
        both = best_of(5, lambda: compare_results(read_result(a), read_result(b)))
        command = [sys.executable, "-m", "ppc_cosim.cli", "compare", str(a), str(b), "--failing-only"]
        whole = best_of(3, lambda: subprocess.run(command, check=True, capture_output=True))
        start = time.perf_counter()
        rbig = read_result(big)
        read_big = time.perf_counter() - start
        start = time.perf_counter()
        compare_results(rbig, rbig)
        compare_big = time.perf_counter() - start
        size = big.stat().st_size / 1e6
    print(f"20001 rows x 40 signals: read one file {read_a:.3f} s, compare (interpolated) {compare:.3f} s,")
    print(f"  read both + compare {both:.3f} s; whole command in a new interpreter {whole:.3f} s")
    print(
        f"{args.rows_big} rows x 40 signals ({size:.0f} MB): "
        f"read {read_big:.2f} s, compare {compare_big:.2f} s"
    )


if __name__ == "__main__":
    main()
