"""What every figure module shares: matplotlib without a display, the folder figures go to, and how
a figure is saved (formats and resolution: :class:`FigureOptions`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

from ..errors import PpcCosimError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURE_FORMATS", "FigureOptions", "figure_folder", "pyplot", "save_figure"]

FIGURE_FORMATS = ("png", "pdf", "svg")
"""The formats a figure can be written in: PNG (raster, at ``dpi``), PDF and SVG (vector)."""

DEFAULT_DPI = 120
"""The PNG resolution of every figure unless --dpi says otherwise, dots per inch."""

_VECTOR_STYLE: Any = {  # matplotlib types rc keys as Literals
    "svg.fonttype": "none",  # text stays text in an SVG (editable, searchable)
    "svg.hashsalt": "ppc-cosim",  # the same figure gives the same SVG ids every time
    "pdf.fonttype": 42,  # TrueType fonts, not Type 3 (what journals ask for)
}
_NO_DATE = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}
"""Metadata that would make two drawings of the same figure differ."""


@dataclass(frozen=True)
class FigureOptions:
    """The files each figure is written as: one per format in ``formats``, a PNG at ``dpi`` dots per inch."""

    formats: tuple[str, ...] = ("png",)
    dpi: int = DEFAULT_DPI

    @classmethod
    def parse(cls, formats: str | None = None, dpi: int | None = None) -> FigureOptions:
        """Options from ``--figure-format png,pdf,svg`` and ``--dpi N``; PpcCosimError (one line) if bad."""
        chosen = tuple(dict.fromkeys(f.strip().lower() for f in (formats or "png").split(",") if f.strip()))
        unknown = [f for f in chosen if f not in FIGURE_FORMATS]
        if unknown or not chosen:
            raise PpcCosimError(
                f"--figure-format {formats!r}: expected a comma-separated list of {', '.join(FIGURE_FORMATS)}"
            )
        resolution = DEFAULT_DPI if dpi is None else dpi
        if not 10 <= resolution <= 2400:
            raise PpcCosimError(f"--dpi {resolution}: expected dots per inch from 10 to 2400")
        return cls(chosen, resolution)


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


def save_figure(fig: Figure, folder: Path, stem: str, options: FigureOptions | None = None) -> list[Path]:
    """Write ``fig`` as ``folder/stem.FORMAT`` for each of the options' formats, close it; the files."""
    import matplotlib

    options = options or FigureOptions()
    written: list[Path] = []
    with matplotlib.rc_context(_VECTOR_STYLE):
        for fmt in options.formats:
            path = folder / f"{stem}.{fmt}"
            fig.savefig(path, dpi=options.dpi, metadata=_NO_DATE.get(fmt))
            written.append(path)
    pyplot().close(fig)
    return written
