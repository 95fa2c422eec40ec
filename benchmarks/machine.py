"""The machine a benchmark ran on: CPU, cores, operating system and the versions that matter."""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from pathlib import Path

import numpy as np
from report import load_average


def _cpu() -> str:
    """The CPU's name from /proc/cpuinfo, with family, model, clock and 'virtual machine' if known."""
    info: dict[str, str] = {}
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    cpu = info.get("model name") or platform.processor() or "unknown"
    details = [
        f"family {info['cpu family']} model {info['model']}" if "cpu family" in info else "",
        f"{float(info['cpu MHz']):.0f} MHz" if "cpu MHz" in info else "",
        "virtual machine" if "hypervisor" in info.get("flags", "").split() else "",
    ]
    return cpu + "".join(f", {d}" for d in details if d)


def _version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def machine_info() -> dict[str, str]:
    """CPU (from /proc/cpuinfo), cores and the versions that matter."""
    return {
        "cpu": _cpu(),
        "cores": str(os.cpu_count()),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pin": _version("pin"),
        "fmpy": _version("fmpy"),
        "pythonfmu": _version("pythonfmu"),
        "pythonfmu3": _version("pythonfmu3"),
        "load average at start": load_average(),
    }
