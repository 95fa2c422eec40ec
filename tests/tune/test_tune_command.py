"""The ppc-cosim tune command end to end (on an existing cluster via --scheduler), and the Pareto
front of the figures."""

from __future__ import annotations

import itertools
import random

from ppc_cosim.cli import main
from ppc_cosim.cosim.tune.figures import pareto_front


def test_the_command_writes_the_table_the_files_and_the_figures(short_fair, tmp_path, tune_client, capsys):
    """Exit 0; the summary names both controllers; trials.csv, best.toml, pareto.png and history.png exist;
    resumed with --figure-format pdf the figures are PDFs."""
    out = tmp_path / "out"
    address = tune_client.scheduler.address
    argv = ["tune", str(short_fair(trials=2)), "--out", str(out), "--scheduler", address, "--seed", "3"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "| PPC_STSMC | 2 |" in printed and "| SMC | 2 |" in printed
    assert "4 trial(s)" in printed and "trials/min" in printed
    assert (out / "trials.csv").read_text().count("\n") == 1 + 4
    assert (out / "best.toml").is_file() and (out / "study.journal").is_file()
    for name in ("pareto.png", "history.png"):
        assert (out / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main([*argv, "--resume", "--trials", "3", "--figure-format", "pdf"]) == 0
    assert "2 trial(s)" in capsys.readouterr().out  # one more per controller, nothing repeated
    for name in ("pareto.pdf", "history.pdf"):
        assert (out / "figures" / name).read_bytes()[:5] == b"%PDF-"


def test_the_pareto_front_is_the_set_of_undominated_points():
    """Against brute force on random points with ties: a point is on the front iff none is at least as
    good in both coordinates and better in one."""
    rng = random.Random(7)
    for _ in range(50):
        points = [(rng.randint(0, 9), rng.randint(0, 9)) for _ in range(rng.randint(1, 15))]
        undominated = {p for p in points if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in points)}
        assert set(pareto_front(points)) == undominated
        assert all(a[0] < b[0] for a, b in itertools.pairwise(pareto_front(points)))
