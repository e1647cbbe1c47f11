"""Where every figure of a run goes through: matplotlib without a display, and the files.

:func:`save_figure` writes one figure in each requested format atomically (PNG at :data:`DPI`
dpi, PDF, SVG) and closes it; :func:`pyplot` is ``matplotlib.pyplot`` on the Agg backend.
"""

from __future__ import annotations

from pathlib import Path

DPI = 200
"""Resolution of the PNGs, dots per inch."""
FORMATS = ("png", "pdf", "svg")
"""File formats a figure can be written in."""
DEFAULT_FORMATS = ("png", "pdf")


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix of ``formats`` atomically and close it."""
    from slidesim.io.atomic import atomic_path

    plt = pyplot()
    written = []
    try:
        for fmt in formats:
            target = Path(path).with_suffix(f".{fmt}")
            with atomic_path(target) as tmp:
                fig.savefig(tmp, dpi=DPI, format=fmt, metadata=None if fmt != "pdf" else
                            {"Creator": "slidesim"})
            written.append(target)
    finally:
        plt.close(fig)
    return written
