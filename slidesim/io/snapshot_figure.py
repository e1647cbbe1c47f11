"""``snapshots``: the slope at a few frames of a run (thesis fig. 5.10).

One panel per frame (start, failure, mid-run, end), true scale (x and y in m, equal aspect),
cropped to where the disks go: every disk filled with its layer's colour (matplotlib tab10,
the colours of the ParaView script too), weakened disks marked by a magenta dot of 0.4 times their
radius on top (the thesis' magenta; the layer colour stays visible around it), the water
table as a blue line with a light-blue band down to the ground where it lies above it, and the section's lines with their
names. The titles give the time, the water level, the phase and the counts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slidesim.io.figure_output import DEFAULT_FORMATS, pyplot, save_figure

WEAKENED_COLOUR = (0.85, 0.0, 0.85, 1.0)
WATER_COLOUR = "#00a6ff"
WEAKENED_DOT = 0.4
"""Radius of the weakened mark, in disk radii (its area: 16 % of the disk)."""


def _draw_water(ax, surface: np.ndarray, ground_x: np.ndarray, ground_y: np.ndarray) -> None:
    """The water table where it lies above the ground (the lowest section line), as a line
    with a light band down to the ground: the saturated part of the slope."""
    order = np.argsort(surface[:, 0])
    wy = np.interp(ground_x, surface[order, 0], surface[order, 1], left=np.nan, right=np.nan)
    above = np.isfinite(ground_y) & np.isfinite(wy) & (wy > ground_y)
    if not above.any():
        return
    wy_shown = np.where(above, wy, np.nan)
    ax.fill_between(ground_x, ground_y, wy, where=above, color=WATER_COLOUR, alpha=0.12, lw=0,
                    zorder=0)
    ax.plot(ground_x, wy_shown, color=WATER_COLOUR, lw=1.4, zorder=3)


def snapshot_frames(res) -> list[int]:
    """Frames shown: the first, failure (the first frame at or after it), the middle and the
    last (fewer when the run has ≤ 4 frames)."""
    times = res["frames/time"]
    n = len(times)
    if n <= 4:
        return list(range(n))
    picks = [0]
    tc = res.summary.get("critical_time_s")
    if tc is not None:
        picks.append(int(np.searchsorted(times, tc)))
    picks += [n // 2, n - 1]
    return sorted({min(max(p, 0), n - 1) for p in picks})


def _phase_at(phases: dict, t: float) -> str:
    current = "static"
    for name in ("static", "destabilisation", "triggering", "propagation"):
        if phases.get(name) is not None and t >= phases[name]:
            current = name
    return current


def _extent(res, lines: dict[str, np.ndarray]) -> tuple[tuple[float, float], tuple[float, float]]:
    """(xlim, ylim) m: where the disks go over the run, with the line points inside that x
    range, padded by 4 % of the width."""
    pos = res["frames/position"]
    finite = pos[np.isfinite(pos).all(axis=2)]
    r = float(np.nanmax(res["disks/radius"])) if len(res["disks/radius"]) else 1.0
    if len(finite):
        x0, x1 = finite[:, 0].min() - r, finite[:, 0].max() + r
    else:
        allx = np.concatenate([p[:, 0] for p in lines.values()])
        x0, x1 = allx.min(), allx.max()
    pad = 0.04 * (x1 - x0)
    x0, x1 = x0 - pad, x1 + pad
    ys = [finite[:, 1]] if len(finite) else []
    for p in lines.values():
        # the line's points in the window and its heights at the window's edges
        xs = np.clip(p[:, 0], x0, x1)
        ys.append(np.interp(xs, p[:, 0], p[:, 1]) if np.all(np.diff(p[:, 0]) > 0)
                  else p[(p[:, 0] >= x0) & (p[:, 0] <= x1), 1])
    ally = np.concatenate(ys)
    ypad = max(0.08 * (ally.max() - ally.min()), 4 * r)
    return (x0, x1), (ally.min() - ypad, ally.max() + ypad)


def _draw_disks(ax, x, r, colours, alive):
    from matplotlib.collections import EllipseCollection

    ax.add_collection(EllipseCollection(
        2 * r[alive], 2 * r[alive], np.zeros(alive.sum()), units="xy", offsets=x[alive],
        offset_transform=ax.transData, facecolors=np.asarray(colours)[alive],
        edgecolors="none"))


def _zoom_window(res, lines, xlim, ylim) -> tuple[tuple[float, float], tuple[float, float]]:
    """(xlim, ylim) m of the detail panel: around the frontal buttress (where the thesis sees
    the deformation start), else the disks' initial front; a fifth of the panel's width."""
    roles = dict(zip(res.line_names, [str(r) for r in res["section/line_roles"]]))
    bf = next((n for n, role in roles.items() if role == "buttress"), None)
    if bf is not None:
        cx, cy = lines[bf].mean(axis=0)
    else:
        x0 = res["frames/position"][0]
        front = np.nanargmax(x0[:, 0])
        cx, cy = x0[front]
    w = 0.2 * (xlim[1] - xlim[0])
    h = min(0.6 * w, ylim[1] - ylim[0])
    return (cx - 0.6 * w, cx + 0.4 * w), (cy - 0.5 * h, cy + 0.5 * h)


def snapshots(res, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    """Thesis fig. 5.10 (module docstring), with a detail of the toe beside each panel."""
    from matplotlib.patches import Rectangle

    from slidesim.analysis.runout import ground_height

    plt = pyplot()
    frames = snapshot_frames(res)
    r = res["disks/radius"]
    domain = res["disks/domain"]
    names = [str(s) for s in res["disks/domain_names"]]
    cmap = plt.get_cmap("tab10")
    layer_colour = np.array([cmap(int(d) % 10) if d >= 0 else (0.5, 0.5, 0.5, 1) for d in domain])
    lines = {name: np.asarray(res[f"section/lines/{name}"], float) for name in res.line_names}
    xlim, ylim = _extent(res, lines)
    zx, zy = _zoom_window(res, lines, xlim, ylim)
    aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    width = 14.0
    panel = min(max(0.72 * width * aspect, 2.0), 5.0)
    fig, axes = plt.subplots(len(frames), 2, figsize=(width, panel * len(frames) + 1.2),
                             squeeze=False, layout="constrained",
                             gridspec_kw={"width_ratios": [2.6, 1.0]})
    all_x = res["frames/position"]
    phases = res.summary.get("phases") or {}
    water = res["frames/water_table"] if "frames/water_table" in res else None
    ground_x = np.linspace(min(xlim[0], zx[0]), max(xlim[1], zx[1]), 1200)
    ground_y = ground_height(list(lines.values()), ground_x)
    for row, k in enumerate(frames):
        x = all_x[k]
        alive = np.all(np.isfinite(x), axis=1)
        weak = res["frames/weakened"][k].astype(bool) & alive
        sub = res["frames/submerged"][k].astype(bool) & alive
        for ax, (wx, wy) in zip(axes[row], ((xlim, ylim), (zx, zy))):
            if water is not None and len(water[k]) >= 2:
                _draw_water(ax, water[k], ground_x, ground_y)
            _draw_disks(ax, x, r, layer_colour, alive)
            if weak.any():
                _draw_disks(ax, x, WEAKENED_DOT * r, np.tile(WEAKENED_COLOUR, (len(r), 1)),
                            weak)
            placed: list[np.ndarray] = []
            for name, p in lines.items():
                ax.plot(p[:, 0], p[:, 1], color="k", lw=1.0, zorder=4)
                inside = (p[:, 0] >= wx[0]) & (p[:, 0] <= wx[1])
                if inside.any():
                    q = p[inside][len(p[inside]) // 2]
                    if any(np.hypot(*(q - o)) < 0.03 * (wx[1] - wx[0]) for o in placed):
                        continue  # two names on one point: keep the first
                    placed.append(q)
                    ax.annotate(name, q, xytext=(3, -9), textcoords="offset points",
                                fontsize=7, zorder=5, annotation_clip=True)
            ax.set_xlim(*wx)
            ax.set_ylim(*wy)
            ax.set_aspect("equal")
            ax.set_ylabel("y (m)", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[row, 0].add_patch(Rectangle((zx[0], zy[0]), zx[1] - zx[0], zy[1] - zy[0],
                                         fill=False, lw=0.6, ls="--", color="0.4", zorder=6))
        t = res["frames/time"][k]
        h = res["frames/water_level"][k]
        axes[row, 0].set_title(
            f"t = {t:.1f} s ({_phase_at(phases, t)}), water level {h:.1f} m: "
            f"{int(alive.sum())} disks, {int(sub.sum())} submerged, {int(weak.sum())} "
            "weakened", fontsize=8)
        axes[row, 1].set_title("detail at the toe (dashed box)", fontsize=8)
    handles = [plt.Line2D([], [], ls="", marker="o", color=cmap(i % 10), label=n)
               for i, n in enumerate(names)]
    handles.append(plt.Line2D([], [], ls="", marker="o", color=WEAKENED_COLOUR, markersize=4,
                              label="weakened (dot)"))
    if water is not None and water.shape[1] >= 2:
        handles.append(plt.Line2D([], [], color=WATER_COLOUR, label="water table"))
    axes[0, 0].legend(handles=handles, fontsize=7, ncol=len(handles), loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("x (m, along the slide direction)", fontsize=8)
    fig.suptitle("The slide from its initial position to its deposit, disks coloured by layer "
                 "(cf. thesis fig. 5.10)", fontsize=10)
    return save_figure(fig, path, formats)
