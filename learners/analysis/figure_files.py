"""Figures as files: matplotlib without a display, and a figure written as PNG and SVG.

Every figure the project writes (`evonav train`'s curves, `evonav study`'s, the reproduction's) goes through
here, so none needs a display and all are closed once written (a long report draws dozens).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (files only). Imported when first drawn: the training workers that
    import the modules drawing figures never pay for matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, stem: Path) -> list[Path]:
    """`fig` as stem.png and stem.svg, then closed; the paths written."""
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    for path in paths:
        fig.savefig(path)
    pyplot().close(fig)
    return paths
