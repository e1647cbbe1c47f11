"""Figures of a landslide run, read from its ``result.h5`` (Agg PNGs a geologist would look at).

- ``boundary_forces.png``: the line resultants against time — N'_SR, U_SR, T_SR, N'_BF, T_BF and
  every other line — over the water level, with the four phases shaded (thesis fig. 5.11);
- ``snapshots.png``: the slope at a few frames (start, failure, mid-run, end) coloured by layer,
  with submerged disks and weakened disks marked (fig. 5.10);
- ``deposit_profile.png``: the initial and final deposit thickness along the section, the
  final one split by layer of origin;
- ``energy.png``: kinetic energy, max and mean speed, water level and solver sweeps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PHASE_COLOURS = {"static": "#dddddd", "destabilisation": "#ffe9a8", "triggering": "#ffc48a",
                 "propagation": "#f59c9c"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    """Write ``fig`` as a PNG atomically (:mod:`slidesim.io.atomic`) and close it."""
    from slidesim.io.atomic import atomic_path

    plt = _plt()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path


def _fmt(value, spec: str, unit: str = "") -> str:
    """A summary number for a title; "—" where it is missing (null, e.g. a diverged run)."""
    if value is None or not np.isfinite(value):
        return "—"
    return f"{value:{spec}}{unit}"


def _shade_phases(ax, phases: dict, t_end: float) -> None:
    order = ["static", "destabilisation", "triggering", "propagation"]
    starts = [(name, phases.get(name)) for name in order if phases.get(name) is not None]
    for k, (name, t0) in enumerate(starts):
        t1 = starts[k + 1][1] if k + 1 < len(starts) else t_end
        ax.axvspan(t0, t1, color=PHASE_COLOURS[name], alpha=0.5, lw=0, label=name)


def boundary_forces(res, path: Path) -> Path:
    plt = _plt()
    t = res["series/time"]
    summary = res.summary
    phases = summary.get("phases") or {}
    names = res.line_names
    roles = dict(zip(names, [str(r) for r in res["section/line_roles"]]))
    fig, (ax, axw) = plt.subplots(2, 1, figsize=(10, 7), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    if len(t):
        _shade_phases(ax, phases, float(t[-1]))
    step = max(1, len(t) // 4000)
    for name in names:
        s = res.line_series(name)
        if roles.get(name) == "wall" and not np.any(np.abs(s["normal_effective"]) > 0):
            continue
        ax.plot(t[::step], s["normal_effective"][::step] / 1e6, label=f"N'_{name}")
        ax.plot(t[::step], s["tangential"][::step] / 1e6, ls="--", label=f"T_{name}")
        if np.any(s["pore_pressure"] != 0):
            ax.plot(t[::step], s["pore_pressure"][::step] / 1e6, ls=":", label=f"U_{name}")
    ax.set_ylabel("resultant (MN per m of slice)")
    ax.set_title("Boundary forces (cf. thesis fig. 5.11); shaded: static, destabilisation, "
                 "triggering, propagation", fontsize=9)
    ax.legend(fontsize=7, ncol=4, loc="best")
    ax.grid(alpha=0.3)
    axw.plot(t, res["series/water_level"], color="tab:blue")
    hc = summary.get("critical_water_height_m")
    if hc is not None and summary.get("critical_time_s") is not None:
        axw.axvline(summary["critical_time_s"], color="k", lw=0.8)
        axw.annotate(f"failure: h_w = {_fmt(hc, '.1f', ' m')}", (summary["critical_time_s"], hc),
                     fontsize=8)
    axw.set(xlabel="time since the relaxed state (s)", ylabel="water level (m)")
    axw.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def _snapshot_frames(res) -> list[int]:
    times = res["frames/time"]
    n = len(times)
    if n <= 4:
        return list(range(n))
    picks = [0]
    tc = res.summary.get("critical_time_s")
    if tc is not None:
        picks.append(int(np.searchsorted(times, tc)))
    picks += [n // 2, n - 1]
    out = []
    for p in picks:
        p = min(max(p, 0), n - 1)
        if p not in out:
            out.append(p)
    return sorted(out)


def _draw_disks(ax, x, r, colours, edge=None):
    from matplotlib.collections import EllipseCollection

    alive = np.all(np.isfinite(x), axis=1)
    col = EllipseCollection(2 * r[alive], 2 * r[alive], np.zeros(alive.sum()), units="xy",
                            offsets=x[alive], offset_transform=ax.transData,
                            facecolors=np.asarray(colours)[alive],
                            edgecolors=edge[alive] if edge is not None else "none",
                            linewidths=0.3)
    ax.add_collection(col)


def snapshots(res, path: Path) -> Path:
    plt = _plt()
    frames = _snapshot_frames(res)
    r = res["disks/radius"]
    domain = res["disks/domain"]
    cmap = plt.get_cmap("tab10")
    layer_colour = np.array([cmap(int(d) % 10) if d >= 0 else (0.5, 0.5, 0.5, 1) for d in domain])
    fig, axes = plt.subplots(len(frames), 1, figsize=(12, 2.6 * len(frames) + 0.6), squeeze=False)
    all_x = res["frames/position"]
    finite = all_x[np.isfinite(all_x).all(axis=2)]
    lines = {name: res[f"section/lines/{name}"] for name in res.line_names}
    pts = np.vstack(list(lines.values()) + ([finite] if len(finite) else []))
    xlim = (pts[:, 0].min() - 20, pts[:, 0].max() + 20)
    ylim = (pts[:, 1].min() - 20, pts[:, 1].max() + 20)
    for ax, k in zip(axes[:, 0], frames):
        x = all_x[k]
        colours = layer_colour.copy()
        sub = res["frames/submerged"][k].astype(bool)
        weak = res["frames/weakened"][k].astype(bool)
        colours[sub] = 0.55 * colours[sub] + 0.45 * np.array([0.1, 0.3, 1.0, 1.0])
        edge = np.array([(0.8, 0.0, 0.0, 1.0) if w else (0, 0, 0, 0) for w in weak])
        _draw_disks(ax, x, r, colours, edge)
        for name, p in lines.items():
            ax.plot(p[:, 0], p[:, 1], color="k", lw=1)
            ax.annotate(name, p[len(p) // 2], fontsize=7)
        t = res["frames/time"][k]
        h = res["frames/water_level"][k]
        ax.set_title(f"t = {t:.1f} s, water level {h:.1f} m — {int(sub.sum())} submerged "
                     f"(blue tint), {int(weak.sum())} weakened (red edge)", fontsize=8)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    names = [str(s) for s in res["disks/domain_names"]]
    handles = [plt.Line2D([], [], ls="", marker="o", color=cmap(i % 10), label=n)
               for i, n in enumerate(names)]
    axes[0, 0].legend(handles=handles, fontsize=7, ncol=len(names), loc="upper right")
    axes[-1, 0].set_xlabel("x (m, along the slide direction)")
    fig.suptitle("Snapshots coloured by layer (cf. thesis fig. 5.10)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def deposit_profile(res, path: Path) -> Path:
    from slidesim.analysis.runout import thickness_profile

    plt = _plt()
    r = res["disks/radius"]
    domain = res["disks/domain"]
    names = [str(s) for s in res["disks/domain_names"]]
    lines = [res[f"section/lines/{n}"] for n in res.line_names]
    pos = res["frames/position"]
    allx = np.concatenate([p[:, 0] for p in lines] + [pos[0][:, 0], pos[-1][np.isfinite(pos[-1][:, 0]), 0]])
    x_range = (float(np.nanmin(allx)), float(np.nanmax(allx)))
    width = 4.0 * float(np.nanmax(r))
    p0 = thickness_profile(pos[0], r, lines, domain, len(names), width, x_range)
    p1 = thickness_profile(pos[-1], r, lines, domain, len(names), width, x_range)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax.plot(p0.x_m, p0.thickness_m, color="0.5", label="initial (relaxed)")
    ax.plot(p1.x_m, p1.thickness_m, color="tab:red", label="final")
    ax.set_ylabel("thickness (m, vertical)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    s = res.summary
    ax.set_title(f"Deposit thickness; front travel {_fmt(s.get('runout_front_m'), '.0f', ' m')}, "
                 f"centre of mass travel {_fmt(s.get('runout_com_m'), '.0f', ' m')}", fontsize=9)
    cmap = plt.get_cmap("tab10")
    ax2.stackplot(p1.x_m, p1.by_domain_m, labels=names,
                  colors=[cmap(i % 10) for i in range(len(names))])
    ax2.set(xlabel="x (m)", ylabel="solid-equivalent thickness (m)")
    ax2.set_title("Final deposit by layer of origin", fontsize=9)
    ax2.legend(fontsize=7, ncol=len(names))
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def energy(res, path: Path) -> Path:
    plt = _plt()
    t = res["series/time"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    axes[0].semilogy(t, np.maximum(res["series/kinetic_energy"], 1e-3))
    axes[0].set_ylabel("kinetic energy (J)")
    axes[1].plot(t, res["series/max_velocity"], label="max")
    axes[1].plot(t, res["series/mean_velocity"], label="mean")
    axes[1].set_ylabel("speed (m/s)")
    axes[1].legend(fontsize=8)
    ax3 = axes[2]
    ax3.plot(t, res["series/sweeps"], color="0.4", lw=0.5)
    ax3.set_ylabel("Gauss–Seidel sweeps")
    axw = ax3.twinx()
    axw.plot(t, res["series/water_level"], color="tab:blue")
    axw.set_ylabel("water level (m)", color="tab:blue")
    ax3.set_xlabel("time since the relaxed state (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def make_figures(result, out_dir) -> list[Path]:
    """Write the four figures of a run into ``out_dir``; returns their paths."""
    from slidesim.io.hdf5 import read_result

    res = result if hasattr(result, "data") else read_result(result)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [boundary_forces(res, out / "boundary_forces.png"),
            snapshots(res, out / "snapshots.png"),
            deposit_profile(res, out / "deposit_profile.png"),
            energy(res, out / "energy.png")]
