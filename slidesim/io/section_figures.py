"""Figures of a cross-section and of a deposit (matplotlib, Agg backend, PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

_LINE_COLOURS = {"rupture_surface": "tab:red", "buttress": "tab:purple",
                 "separation_surface": "tab:brown", "wall": "black"}


def _domain_colours(n: int):
    cmap = plt.get_cmap("tab10" if n <= 10 else "viridis")
    return [cmap(k % 10) if n <= 10 else cmap(k / max(n - 1, 1)) for k in range(n)]


def _draw_lines(ax, section, label=True):
    for ln in section.lines:
        colour = _LINE_COLOURS.get(ln.role, "dimgray")
        ax.plot(ln.points[:, 0], ln.points[:, 1], "-", color=colour, lw=1.5, zorder=3)
        if label:
            mid = ln.points[len(ln.points) // 2 - (1 if len(ln.points) % 2 == 0 else 0):][:2].mean(axis=0)
            ax.annotate(f"{ln.name} ({ln.role})", mid, textcoords="offset points", xytext=(4, -10),
                        fontsize=7, color=colour, zorder=4)


def _finish(fig, ax, section, path, title, window=None):
    xmin, ymin, xmax, ymax = section.bounds if window is None else window
    pad = 0.03 * max(xmax - xmin, ymax - ymin) if window is None else 0.0
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    from slidesim.io.atomic import atomic_path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format="png")
    finally:
        plt.close(fig)
    return path


def plot_section(section, path, title: str = "cross-section") -> Path:
    """Domains filled (one colour each, labelled with name and material); lines drawn and
    labelled with name and role. Writes a PNG and returns its path."""
    fig, ax = plt.subplots(figsize=(10, 5))
    colours = _domain_colours(len(section.domains))
    n = len(section.domains)
    for k, (dom, colour) in enumerate(zip(section.domains, colours)):
        ring = np.asarray(dom.polygon.exterior.coords)
        ax.add_patch(PolygonPatch(ring, closed=True, facecolor=colour, alpha=0.5,
                                  edgecolor="k", lw=0.4, zorder=1))
        # stagger the labels along x so that stacked thin layers stay readable
        xmin, ymin, xmax, ymax = dom.polygon.bounds
        x = xmin + (k + 1) / (n + 1) * (xmax - xmin)
        cut = dom.polygon.intersection(shapely.LineString([(x, ymin - 1), (x, ymax + 1)]))
        c = cut.centroid if not cut.is_empty else shapely.point_on_surface(dom.polygon)
        ax.annotate(f"{dom.name} [{dom.material}]", (c.x, c.y), fontsize=7, ha="left", zorder=4,
                    xytext=(6, 6), textcoords="offset points",
                    arrowprops=dict(arrowstyle="-", lw=0.4))
    _draw_lines(ax, section)
    return _finish(fig, ax, section, path, title)


def plot_packing(packing, section, path, title: str | None = None,
                 window: tuple[float, float, float, float] | None = None) -> Path:
    """Disks coloured by domain (layer), over the section's lines. Writes a PNG.

    ``window``: (xmin, ymin, xmax, ymax) m to show a detail; default the whole section."""
    fig, ax = plt.subplots(figsize=(12, 5))
    colours = _domain_colours(len(packing.domain_names))
    patches = [Circle((x, y), r) for (x, y), r in zip(packing.x, packing.r)]
    pc = PatchCollection(patches, facecolors=[colours[k] for k in packing.domain],
                         edgecolors="none", zorder=2)
    ax.add_collection(pc)
    for dom in section.domains:
        ring = np.asarray(dom.polygon.exterior.coords)
        ax.plot(ring[:, 0], ring[:, 1], "-", color="0.4", lw=0.3, zorder=1)
    _draw_lines(ax, section)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c,
                          label=f"{name}: ν = {packing.solid_fraction.get(name, float('nan')):.3f}")
               for name, c in zip(packing.domain_names, colours)]
    ax.legend(handles=handles, fontsize=7, loc="best")
    if title is None:
        title = f"deposit: {packing.n} disks"
    return _finish(fig, ax, section, path, title, window)
