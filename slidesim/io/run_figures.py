"""Figures of a landslide run, read from its ``result.h5`` (matplotlib, Agg), for a report.

Each figure is written as PNG at :data:`DPI` dpi and, by default, as PDF (vector; SVG on
request), atomically (:mod:`slidesim.io.atomic`); forces are per metre of slice (MN/m), times
in seconds since the relaxed state.

- ``boundary_forces``: the line resultants against time (thesis fig. 5.11): the static phase in
  panels of its own — the resultants N'_SR, U_SR, N_SR = N'_SR + U_SR, T_SR, N'_BF, and their
  changes since the start beside μ_SR ΔN'_SR (5.10) and −ΔN'_BF (5.11) — then the whole run
  with the four phases shaded, its y range set by the 0.5–99.5 % quantiles so that impact
  peaks (noted, with their maximum) do not flatten the rest, and the water level;
- ``snapshots``: the slope at the start, at failure, mid-run and at the end (fig. 5.10), disks
  in their layer's colour, weakened disks marked by a magenta dot on top (the layer colour
  stays visible), the water table drawn (:mod:`slidesim.io.snapshot_figure`);
- ``deposit_profile``: initial and final deposit thickness along the section, the final one
  split by layer of origin;
- ``energy``: kinetic energy, max and mean speed, water level and solver sweeps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slidesim.io.figure_output import (  # noqa: F401  (DPI re-exported)
    DEFAULT_FORMATS, DPI, FORMATS, pyplot, save_figure)

PHASE_COLOURS = {"static": "#dddddd", "destabilisation": "#ffe9a8", "triggering": "#ffc48a",
                 "propagation": "#f59c9c"}
MN = 1e6
"""N per MN."""


def _fmt(value, spec: str, unit: str = "") -> str:
    """A summary number for a title; "—" where it is missing (null, e.g. a diverged run)."""
    if value is None or not np.isfinite(value):
        return "—"
    return f"{value:{spec}}{unit}"


def _shade_phases(ax, phases: dict, t_end: float, label: bool = True) -> None:
    order = ["static", "destabilisation", "triggering", "propagation"]
    starts = [(name, phases.get(name)) for name in order if phases.get(name) is not None]
    for k, (name, t0) in enumerate(starts):
        t1 = starts[k + 1][1] if k + 1 < len(starts) else t_end
        ax.axvspan(t0, t1, color=PHASE_COLOURS[name], alpha=0.5, lw=0,
                   label=name if label else None)


def static_window(res) -> tuple[float, float]:
    """(start, end) s of the static phase: from its start to the start of destabilisation,
    else to failure, else the whole run."""
    t = res["series/time"]
    phases = res.summary.get("phases") or {}
    t0 = phases.get("static")
    if t0 is None:
        t0 = float(t[0]) if len(t) else 0.0
    for key in ("destabilisation", "triggering"):
        if phases.get(key) is not None:
            return float(t0), float(phases[key])
    return float(t0), float(t[-1]) if len(t) else 1.0


def _roles(res) -> dict[str, str]:
    return dict(zip(res.line_names, [str(r) for r in res["section/line_roles"]]))


def _line_by_role(res, role: str) -> str | None:
    return next((n for n, r in _roles(res).items() if r == role), None)


SMOOTHING_S = 1.0
"""Window of the moving average drawn over the per-step resultants of the whole run, s
(at most a fiftieth of the run)."""

_COLOURS = {("N'", "sr"): "tab:blue", ("T", "sr"): "tab:red", ("U", "sr"): "tab:cyan",
            ("N'", "bf"): "tab:green", ("T", "bf"): "tab:olive", ("U", "bf"): "tab:gray"}
_OTHER_COLOURS = ("tab:pink", "tab:purple", "tab:brown", "tab:orange")


def _series_colour(sym: str, name: str | None, sr: str | None, bf: str | None) -> str:
    """One colour per quantity, the same in every panel."""
    which = "sr" if name == sr else "bf" if name == bf else None
    if which is not None:
        return _COLOURS[(sym, which)]
    return _OTHER_COLOURS[sum(map(ord, name or "")) % len(_OTHER_COLOURS)]  # stable


def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    """Trailing moving average over n samples (the first ones over what there is)."""
    if n <= 1 or len(y) < 2:
        return np.asarray(y, float)
    c = np.cumsum(np.concatenate([[0.0], np.asarray(y, float)]))
    k = np.arange(1, len(y) + 1)
    lo = np.maximum(k - n, 0)
    return (c[k] - c[lo]) / (k - lo)


def _name_phases(ax, phases: dict, t_end: float) -> None:
    """The phase names at the top of their shaded spans."""
    import matplotlib.transforms as mtransforms

    order = ["static", "destabilisation", "triggering", "propagation"]
    starts = [(n, phases.get(n)) for n in order if phases.get(n) is not None]
    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for k, (name, t0) in enumerate(starts):
        t1 = starts[k + 1][1] if k + 1 < len(starts) else t_end
        narrow = (t1 - t0) < 0.08 * t_end
        ax.text(t0 if narrow else 0.5 * (t0 + t1), 0.9 if not narrow else 0.55, name,
                transform=trans, fontsize=7, ha="left" if narrow else "center",
                rotation=90 if narrow else 0, color="0.25")


def _robust_limits(values: list[np.ndarray]) -> tuple[float, float, float]:
    """(low, high, largest |value|): the 0.5–99.5 % quantiles of all values, widened by 10 %."""
    allv = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.zeros(1)
    lo, hi = np.percentile(allv, [0.5, 99.5])
    pad = 0.1 * max(hi - lo, 1e-9)
    return float(min(lo - pad, 0.0)), float(hi + pad), float(np.max(np.abs(allv)))


def boundary_forces(res, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    """Thesis fig. 5.11 (module docstring)."""
    plt = pyplot()
    t = res["series/time"]
    summary = res.summary
    phases = summary.get("phases") or {}
    sr, bf = _line_by_role(res, "rupture_surface"), _line_by_role(res, "buttress")
    mu = dict(zip(res.line_names, res["section/line_mu_s"])) if "section/line_mu_s" in res else {}
    fig = plt.figure(figsize=(11, 10), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=[1.25, 1.6, 0.7])
    ax_s, ax_d = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    ax = fig.add_subplot(grid[1, :])
    axw = fig.add_subplot(grid[2, :], sharex=ax)
    t0, t1 = static_window(res)
    win = (t >= t0) & (t <= t1)
    colours = {"N'": _series_colour("N'", sr, sr, bf), "U": _series_colour("U", sr, sr, bf),
               "N": "0.35", "T": _series_colour("T", sr, sr, bf),
               "N'_BF": _series_colour("N'", bf, sr, bf)}
    series = {name: res.line_series(name) for name in res.line_names}
    if sr is not None and np.count_nonzero(win) >= 3:
        s = series[sr]
        tw = t[win]
        n_eff, u, tan = (s[k][win] / MN for k in ("normal_effective", "pore_pressure",
                                                   "tangential"))
        ax_s.plot(tw, n_eff + u, color=colours["N"], ls="--", label=f"N_{sr} = N'_{sr} + U_{sr}")
        ax_s.plot(tw, n_eff, color=colours["N'"], label=f"N'_{sr}")
        ax_s.plot(tw, u, color=colours["U"], label=f"U_{sr}")
        ax_s.plot(tw, tan, color=colours["T"], label=f"T_{sr}")
        m = mu.get(sr)
        ax_d.plot(tw, tan - tan[0], color=colours["T"], label=f"ΔT_{sr}")
        if m is not None and np.isfinite(m):
            ax_d.plot(tw, m * (n_eff - n_eff[0]), color=colours["N'"], ls="--",
                      label=f"μ_{sr} ΔN'_{sr} (5.10), μ = {m:.2g}")
        if bf is not None:
            nb = series[bf]["normal_effective"][win] / MN
            ax_s.plot(tw, nb, color=colours["N'_BF"], label=f"N'_{bf}")
            ax_d.plot(tw, -(nb - nb[0]), color=colours["N'_BF"], ls=":",
                      label=f"−ΔN'_{bf} (5.11)")
        h = res["series/water_level"][win]
        ax_s.set_title(f"Static phase, {t0:.0f}–{t1:.0f} s (water level {h[0]:.1f} → "
                       f"{h[-1]:.1f} m): resultants", fontsize=9)
        ax_d.set_title("Static phase: changes since its start", fontsize=9)
    else:
        for a in (ax_s, ax_d):
            a.text(0.5, 0.5, "no static phase in this run" if sr is not None else
                   "no rupture surface in this section", transform=a.transAxes, ha="center",
                   fontsize=9, color="0.3")
            a.set_xticks([])
            a.set_yticks([])
    for a, ylabel in ((ax_s, "resultant (MN/m)"), (ax_d, "change (MN/m)")):
        a.set(xlabel="time (s)", ylabel=ylabel)
        a.grid(alpha=0.3)
        if a.lines:
            a.legend(fontsize=7, loc="best")
    if len(t):
        _shade_phases(ax, phases, float(t[-1]), label=False)
        _shade_phases(axw, phases, float(t[-1]), label=False)
        _name_phases(ax, phases, float(t[-1]))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    smoothing = min(SMOOTHING_S, span / 50)  # a short run keeps its shape
    window = max(1, int(round(smoothing / dt)))
    step = max(1, len(t) // 6000)
    plotted = []
    for name in res.line_names:
        s = series[name]
        role = _roles(res).get(name)
        if not np.any(np.abs(s["normal_effective"]) > 0) and role in ("wall", None):
            continue
        keys = (("normal_effective", "-", "N'"), ("tangential", "--", "T"),
                ("pore_pressure", ":", "U")) if name in (sr, bf) else (
                (("normal_effective", "-", "N'"),))
        for key, ls, sym in keys:
            y = s[key] / MN
            if sym == "U" and not np.any(y != 0):
                continue
            colour = _series_colour(sym, name, sr, bf)
            ax.plot(t[::step], y[::step], color=colour, lw=0.4, alpha=0.35)
            ax.plot(t, _moving_average(y, window), color=colour, ls=ls, lw=1.3,
                    label=f"{sym}_{name}")
            plotted.append(y)
    lo, hi, peak = _robust_limits(plotted)
    ax.set_ylim(lo, hi)
    if peak > hi:
        ax.text(0.01, 0.97, f"peaks up to {peak:,.0f} MN/m are off the scale (axis: the "
                "0.5–99.5 % range); thin: every step, thick: "
                f"{smoothing:.2g} s moving average", transform=ax.transAxes, fontsize=7,
                va="top")
    ax.set_ylabel("resultant (MN/m)")
    ax.set_title("Whole run, phases shaded (cf. thesis fig. 5.11)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.grid(alpha=0.3)
    ax.tick_params(labelbottom=False)
    axw.plot(t, res["series/water_level"], color="tab:blue")
    hc, tc = summary.get("critical_water_height_m"), summary.get("critical_time_s")
    if hc is not None and tc is not None:
        for a in (ax, axw):
            a.axvline(tc, color="k", lw=0.8)
        axw.annotate(f" failure: h_w = {_fmt(hc, '.1f', ' m')}", (tc, hc), fontsize=8,
                     va="bottom")
    axw.set(xlabel="time since the relaxed state (s)", ylabel="water level (m)")
    axw.grid(alpha=0.3)
    fig.suptitle("Forces on the rupture surface and the frontal buttress (per metre of slice)",
                 fontsize=11)
    return save_figure(fig, path, formats)


def deposit_profile(res, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    from slidesim.analysis.runout import thickness_profile

    plt = pyplot()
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
    return save_figure(fig, path, formats)


def energy(res, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    plt = pyplot()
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
    return save_figure(fig, path, formats)




def _snapshots(res, path: Path, formats=DEFAULT_FORMATS) -> list[Path]:
    from slidesim.io.snapshot_figure import snapshots

    return snapshots(res, path, formats)


FIGURES = {"boundary_forces": boundary_forces, "snapshots": _snapshots,
           "deposit_profile": deposit_profile, "energy": energy}
"""Name → function of every figure (the names of ``slidesim plot --only``)."""


def figure_files() -> tuple[str, ...]:
    """Every file name :func:`make_figures` may write (each figure in each format)."""
    return tuple(f"{name}.{fmt}" for name in FIGURES for fmt in FORMATS)


def _chosen(only, formats) -> list[str]:
    """The names of the figures ``only`` picks (default all), checked with ``formats``."""
    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    bad = [f for f in formats if f not in FORMATS]
    if unknown or bad or not formats:
        raise ValueError(f"unknown figure(s) {', '.join(unknown)} or format(s) "
                         f"{', '.join(bad) or '(none)'}: choose from {', '.join(FIGURES)} "
                         f"and {', '.join(FORMATS)}")
    return names


def _in_order(paths, names: list[str]) -> list[Path]:
    """``paths`` PNGs first, each format in the order of ``names``."""
    return sorted(paths, key=lambda p: (p.suffix != ".png", names.index(p.stem)))


def figure_paths(out_dir, only=None, formats=DEFAULT_FORMATS) -> list[Path]:
    """The paths :func:`make_figures` writes for these arguments, in the order it returns
    them, without drawing anything: a run lists them in ``result.h5`` before the figures,
    which are drawn from that file, exist."""
    names = _chosen(only, formats)
    out = Path(out_dir)
    return _in_order([out / f"{name}.{fmt}" for name in names for fmt in formats], names)


def make_figures(result, out_dir, only=None, formats=DEFAULT_FORMATS) -> list[Path]:
    """Write the figures of a run (``only``: some of :data:`FIGURES`, default all) into
    ``out_dir`` in ``formats``; returns their paths, PNGs first (:func:`figure_paths`)."""
    from slidesim.io.hdf5 import read_result

    names = _chosen(only, formats)
    res = result if hasattr(result, "data") else read_result(result)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [p for name in names for p in FIGURES[name](res, out / f"{name}.png", formats)]
    return _in_order(paths, names)
