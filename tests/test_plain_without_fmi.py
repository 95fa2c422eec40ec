"""The plain-Python tests (models and control laws) need neither fmpy nor pythonfmu."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLAIN_TESTS = [
    "tests/test_robot.py",
    "tests/test_plant.py",
    "tests/test_reference.py",
    "tests/test_toml_writer.py",
    "tests/laws",
]
BLOCKER = """import sys

for name in ("fmpy", "pythonfmu"):
    sys.modules[name] = None  # every later `import fmpy`, `from pythonfmu import ...` raises ImportError
"""
PROBE = """import block_fmi
for name in ("fmpy", "pythonfmu"):
    try:
        __import__(name)
    except ImportError:
        print(name)
"""


def test_plain_tests_pass_where_fmpy_and_pythonfmu_cannot_be_imported(tmp_path):
    """With a pytest plugin blocking both imports, the plain tests all pass and none is skipped."""
    (tmp_path / "block_fmi.py").write_text(BLOCKER, encoding="utf-8")
    path = os.pathsep.join([str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])])
    env = {**os.environ, "PYTHONPATH": path}
    probe = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=60)
    assert probe.stdout.split() == ["fmpy", "pythonfmu"], probe.stdout + probe.stderr
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "block_fmi"]
    result = subprocess.run(
        [*command, *PLAIN_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    summary = result.stdout.strip().splitlines()[-1]
    assert " passed" in summary and "skipped" not in summary and "error" not in summary, summary
