"""What every figure module shares: matplotlib without a display, and the folder figures go to."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

__all__ = ["figure_folder", "pyplot"]


def pyplot() -> ModuleType:
    """matplotlib.pyplot on the non-interactive Agg backend (imported on first use: it is slow)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def figure_folder(out_dir: str | Path) -> Path:
    """``out_dir`` as a Path, created with its parents if missing."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    return folder
