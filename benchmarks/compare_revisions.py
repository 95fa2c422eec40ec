"""Before and after: git revisions of the project measured against each other in one session.

    python benchmarks/compare_revisions.py REV [REV ...] [--repeats N] [--stop S] [--write]

Each revision is exported (``git archive``) to a temporary folder and its FMUs are built from it.
Then, repeat by repeat, every revision in turn runs the paper runs of CASES in a fresh process with
its own package (PYTHONPATH): the FMPy master's simulate(), timed as the steady loop per step (its
progress reports; wall and CPU time), the process's CPU time and the process's wall time
(interpreter start, imports, loading the FMUs, the run). On a loaded machine the CPU figures are
the ones to compare. Alternating the revisions spreads the machine's other load over all
of them alike. Prints a Markdown table (medians); ``--write`` puts it in benchmarks/RESULTS.md
under CHANGES_HEADING (run.py keeps that part when it rewrites the rest).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from report import CHANGES_HEADING, RESULTS_MD, load_average

ROOT = Path(__file__).resolve().parent.parent
CASES = (("PPC_STSMC", "paper.toml"), ("PPC_STSMC", "paper_rk4.toml"), ("SMC", "paper.toml"))
"""(run, scenario file): the paper runs measured for each revision."""
MEASURE = """
import json, sys, time
from pathlib import Path
from ppc_cosim.cosim.master import simulate
from ppc_cosim.cosim.scenario import load_scenario, plan_runs
root, run, scenario, stop = Path(sys.argv[1]), sys.argv[2], sys.argv[3], float(sys.argv[4])
plan = next(p for p in plan_runs(load_scenario(root / "scenarios" / scenario).with_options(
    stop=stop, fmu_dir=root / "fmus")) if p.name == run)
marks = []
mark = lambda done, total: marks.append((done, time.perf_counter(), time.process_time()))
outcome = simulate(plan, None, mark)
(k0, t0, c0), (k1, t1, c1) = marks[0], marks[-1]
print(json.dumps({"ok": outcome.ok, "step_us": (t1 - t0) / (k1 - k0) * 1e6,
                  "step_cpu_us": (c1 - c0) / (k1 - k0) * 1e6, "cpu_s": time.process_time()}))
"""
"""The measurement a revision's own interpreter runs (only the master API every revision has)."""


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True, text=True).stdout.strip()


def _export(revision: str, into: Path) -> Path:
    """The revision's files in ``into``, its FMUs built into ``into``/fmus."""
    into.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", revision], cwd=ROOT, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    command = [sys.executable, "-m", "ppc_cosim.cli", "build", "--out", str(into / "fmus")]
    subprocess.run(command, cwd=into, env=_environment(into), check=True, capture_output=True)
    return into


def _environment(root: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": f"{root / 'src'}{os.pathsep}{root}", "PPC_COSIM_FMU_STDERR": "0"}


def _measure(root: Path, run: str, scenario: str, stop: float) -> dict[str, float]:
    """One fresh process of ``root``'s package: its loop us/step, CPU s and wall s."""
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(root), run, scenario, str(stop)],
        cwd=root,
        env=_environment(root),
        capture_output=True,
        text=True,
        check=True,
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    if not result.pop("ok"):
        raise RuntimeError(f"{root}: {run} {scenario} failed")
    return {**result, "wall_s": time.perf_counter() - started}


def _label(revision: str) -> str:
    """`short hash` and the subject's first 60 characters."""
    return f"`{_git('rev-parse', '--short', revision)}` {_git('log', '-1', '--format=%s', revision)[:60]}"


def _table(revisions: list[str], results: dict[tuple[int, int], list[dict[str, float]]]) -> str:
    """One row per revision and case: the medians; the change of the loop's CPU per step from the first."""
    lines = [
        "| revision | run | loop CPU us/step | vs first | loop wall us/step | process CPU s | process wall s"
        " |",
        "|:--|:--|--:|--:|--:|--:|--:|",
    ]
    keys = ("step_cpu_us", "step_us", "cpu_s", "wall_s")
    for c, (run, scenario) in enumerate(CASES):
        plant = "rk4" if "rk4" in scenario else "euler"
        first = statistics.median(r["step_cpu_us"] for r in results[(0, c)])
        for i, revision in enumerate(revisions):
            cpu_step, step, cpu, wall = (statistics.median(r[key] for r in results[(i, c)]) for key in keys)
            change = f"{100 * (cpu_step / first - 1):+.0f}%"
            figures = f"{cpu_step:.1f} | {change} | {step:.1f} | {cpu:.2f} | {wall:.2f}"
            lines.append(f"| {_label(revision)} | {run} {plant} | {figures} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Export, build and measure every revision; print (and with --write, store) the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revisions", nargs="+", help="git revisions, the first is the reference")
    parser.add_argument("--repeats", type=int, default=5, help="fresh processes per revision and case (5)")
    parser.add_argument("--stop", type=float, default=20.0, help="simulated time, s (20)")
    parser.add_argument("--write", action="store_true", help="store the table in benchmarks/RESULTS.md")
    args = parser.parse_args(argv)
    before = load_average()
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_revisions_") as tmp:
        roots = [_export(rev, Path(tmp) / f"r{i}") for i, rev in enumerate(args.revisions)]
        results: dict[tuple[int, int], list[dict[str, float]]] = {}
        for _ in range(args.repeats):
            for c, (run, scenario) in enumerate(CASES):
                for i, root in enumerate(roots):
                    results.setdefault((i, c), []).append(_measure(root, run, scenario, args.stop))
    text = (
        f"{CHANGES_HEADING}\n\n`python benchmarks/compare_revisions.py {' '.join(args.revisions)}"
        f" --repeats {args.repeats} --stop {args.stop:g}`, {time.strftime('%Y-%m-%d %H:%M')}: every revision "
        f"measured in the same session, alternating, {args.repeats} fresh processes each, medians; "
        f"{args.stop:g} s simulated. "
        f"Load average {before} at the start, {load_average()} at the end (other processes were running: "
        "compare the rows with each other, not with other tables).\n\n"
        + _table(args.revisions, results)
        + "\n"
    )
    print(text)
    if args.write:
        old = RESULTS_MD.read_text(encoding="utf-8") if RESULTS_MD.exists() else ""
        start = old.find(CHANGES_HEADING)
        kept = old if start < 0 else old[:start]
        RESULTS_MD.write_text(kept.rstrip("\n") + "\n\n" + text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
