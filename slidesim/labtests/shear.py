"""Periodic simple shear (SPEC §5, thesis 4.2.3).

The sample is periodic in x, between a fixed bottom wall and a top wall that is
pressure-controlled in y (force σ L) and moves at constant speed v in x; both walls have
μ_s = μ_r = 1 so that the grains do not slip on them. Zero gravity. The cumulative shear strain is
γ = x_wall / h.

Recorded every few steps: the contact stress tensor (4.2–4.3, wall contacts included, over the
cell L × h), μ* = −(σ_xy + σ_yx)/(σ_xx + σ_yy) (4.4; the minus sign makes it positive for a top
wall moving +x with compression-positive stresses), the wall ratio τ_wall/σ_wall, ν (4.10) and
ν' of the load-bearing skeleton (4.11). The micromechanical quantities (populations, partial
friction coefficients, k, anisotropy, force PDFs, a'(ξ), μ*(ξ), ξ₀) are averaged over the
snapshots of the last 60 % of the strain.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from slidesim.analysis.fabric import fabric_anisotropy
from slidesim.analysis.networks import (
    POPULATIONS,
    force_classes,
    k_index,
    load_bearing_skeleton,
    partial_friction,
    populations,
    strong_weak,
)
from slidesim.analysis.pdfs import fit_pdf
from slidesim.analysis.stress import (
    contact_geometry,
    principal,
    shear_ratio,
    stress_tensor,
)
from slidesim.io.atomic import write_text
from slidesim.io.finite_json import finite
from slidesim.labtests.sample import Sample


@dataclass
class ShearSettings:
    """The (reduced) protocol: dt s, Gauss–Seidel tolerance, v m/s (None: from
    ``inertial_target`` with γ̇ = v/h), total strain γ, steps between snapshots, the
    confinement time before shearing (s), and the wall friction."""

    dt: float = 5e-3
    tolerance: float = 5e-3
    max_sweeps: int = 200
    v: float | None = None
    inertial_target: float = 5e-3
    gamma_max: float = 2.0
    sample_every: int = 20
    confine_time: float = 0.5
    wall_mu: float = 1.0
    max_step_travel: float = 0.01
    density: float = 2600.0


@dataclass
class ShearResult:
    pressure: float
    gamma: np.ndarray
    mu: np.ndarray
    wall_ratio: np.ndarray
    solid_fraction: np.ndarray
    skeleton_solid_fraction: np.ndarray
    mu_c: float
    mu_c_std: float
    wall_ratio_mean: float
    solid_fraction_mean: float
    skeleton_solid_fraction_mean: float
    partial_friction: dict
    k: float
    anisotropy: float
    anisotropy_strong: float
    anisotropy_weak: float
    pdfs: dict
    classes: dict
    inertial_number: float
    v: float
    n_disks: int
    n_steps: int
    nonconverged_steps: int
    wall_time_s: float
    snapshot: dict = field(repr=False, default_factory=dict)


def _top_y(sim) -> float:
    return float(sim.segments.a[sim.segments.body == sim.line_index("top")][0, 1])


def build(sample: Sample, pressure: float, mu_s: float, mu_r: float, settings: ShearSettings):
    from slidesim.simulation import Simulation, SolverSettings

    x0, x1, y0, y1 = sample.box
    sim = Simulation(dt=settings.dt, gravity=None, periodic_x=(x0, x1),
                     solver=SolverSettings(tolerance=settings.tolerance,
                                           max_sweeps=settings.max_sweeps))
    sim.add_domain("grains", mu_s=mu_s, mu_r=mu_r)
    pad = 2.0 * float(sample.r.max())
    sim.add_line("bottom", [(x0 - pad, y0), (x1 + pad, y0)])
    # lines do not wrap in a periodic box: the moving top wall must stay under every disk over
    # the whole test, so it reaches back by the total travel γ_max h (+ 20 %)
    travel = 1.2 * settings.gamma_max * (y1 - y0) + pad
    sim.add_line("top", [(x1 + pad, y1), (x0 - travel, y1)])
    for wall in ("bottom", "top"):
        sim.set_interaction("grains", wall, mu_s=settings.wall_mu, mu_r=settings.wall_mu)
    sim.add_disks("grains", x=sample.x, r=sample.r, density=settings.density)
    mass = float(np.sum(sim.disks.mass)) / 20.0
    sim.drive_line("top", velocity=(0.0, 0.0), force=(0.0, -pressure * (x1 - x0)), mass=mass,
                   free_axes=(False, True))
    return sim


def run_shear(sample: Sample, pressure: float, mu_s: float, mu_r: float,
              settings: ShearSettings | None = None) -> ShearResult:
    """One simple shear test under ``pressure`` (N/m) on a periodic ``sample``."""
    s = settings or ShearSettings()
    start = time.perf_counter()
    sim = build(sample, pressure, mu_s, mu_r, s)
    x0, x1, y0, _ = sample.box
    period = x1 - x0
    d_mean = float(np.mean(2 * sample.r))
    sim.run(duration=s.confine_time)
    h0 = _top_y(sim) - y0
    v = s.v if s.v is not None else s.inertial_target * math.sqrt(pressure / s.density) * h0 / d_mean
    v = min(v, s.max_step_travel / s.dt)
    sim.drive_line("top", velocity=(v, 0.0), force=(0.0, -pressure * period),
                   mass=float(np.sum(sim.disks.mass)) / 20.0, free_axes=(False, True))
    x_start = float(sim.lines.displacement[sim.line_index("top"), 0])
    rows, snaps = [], []
    disk_area = float(np.sum(np.pi * sim.disks.r**2))

    def record(sim):
        h = _top_y(sim) - y0
        area = period * h
        gamma = (float(sim.lines.displacement[sim.line_index("top"), 0]) - x_start) / h
        g = contact_geometry(sim)
        sigma = stress_tensor(g, area)
        skeleton = load_bearing_skeleton(sim, g)
        res = sim.line_resultant("top").force
        rows.append((gamma, -shear_ratio(sigma), -res[0] / res[1] if res[1] else np.nan,
                     disk_area / area, float(np.sum(np.pi * sim.disks.r[skeleton]**2)) / area))
        snaps.append((gamma, g, area, sigma))

    def done(sim):
        return rows and rows[-1][0] >= s.gamma_max

    sim.run(until=done, callback=record, every=s.sample_every)
    gamma, mu, wall_ratio, nu, nu_sk = (np.array(c) for c in zip(*rows))
    late = gamma >= 0.4 * gamma[-1]
    late_snaps = [sn for sn in snaps if sn[0] >= 0.4 * gamma[-1]]
    partial = {k: [] for k in POPULATIONS}
    aniso, aniso_s, aniso_w, ks = [], [], [], []
    fn, ft, mom = [], [], []
    classes = []
    for _, g, area, sigma in late_snaps:
        pf = partial_friction(g, area, sign=-1.0)
        for k in POPULATIONS:
            partial[k].append(pf[k])
        _, _, theta_sigma = principal(sigma)
        dd = g.subset(g.kind == 0)
        aniso.append(fabric_anisotropy(dd.normal, theta_sigma)["a"])
        strong, weak = strong_weak(dd)
        aniso_s.append(fabric_anisotropy(dd.normal[strong], theta_sigma)["a_signed"])
        aniso_w.append(fabric_anisotropy(dd.normal[weak], theta_sigma)["a_signed"])
        fn.append(dd.fn / dd.fn.mean())
        ft.append(dd.ft / np.abs(dd.ft).mean() if np.any(dd.ft) else dd.ft)
        mom.append(dd.moment / np.abs(dd.moment).mean() if np.any(dd.moment) else dd.moment)
        classes.append(force_classes(g, area, theta_sigma, sign=-1.0))
    partial_mean = {k: float(np.mean(v)) for k, v in partial.items()}
    # a'(ξ), μ*(ξ) averaged class by class over the snapshots
    xi_all = sorted({x for c in classes for x in c["xi"]})
    a_xi = [float(np.mean([c["a_signed"][c["xi"].index(x)] for c in classes if x in c["xi"]]))
            for x in xi_all]
    mu_xi = [float(np.mean([c["mu"][c["xi"].index(x)] for c in classes if x in c["xi"]]))
             for x in xi_all]
    xi0s = [c["xi0"] for c in classes if np.isfinite(c["xi0"])]
    pdfs = {"normal": fit_pdf(np.concatenate(fn)), "tangential": fit_pdf(np.concatenate(ft)),
            "moment": fit_pdf(np.concatenate(mom))}
    inertial = (v / h0) * d_mean / math.sqrt(pressure / s.density)
    last_g, last_area = snaps[-1][1], snaps[-1][2]
    snapshot = {"x": sim.disks.x.copy(), "r": sim.disks.r.copy(), "i": last_g.i, "j": last_g.j,
                "kind": last_g.kind, "branch": last_g.branch, "fn": last_g.fn,
                "period": period, "box": (x0, x1, y0, y0 + last_area / period)}
    return ShearResult(
        pressure=float(pressure), gamma=gamma, mu=mu, wall_ratio=wall_ratio, solid_fraction=nu,
        skeleton_solid_fraction=nu_sk, mu_c=float(np.mean(mu[late])),
        mu_c_std=float(np.std(mu[late])), wall_ratio_mean=float(np.nanmean(wall_ratio[late])),
        solid_fraction_mean=float(np.mean(nu[late])),
        skeleton_solid_fraction_mean=float(np.mean(nu_sk[late])),
        partial_friction=partial_mean, k=k_index(partial_mean),
        anisotropy=float(np.mean(aniso)), anisotropy_strong=float(np.mean(aniso_s)),
        anisotropy_weak=float(np.mean(aniso_w)), pdfs=pdfs,
        classes={"xi": xi_all, "a_signed": a_xi, "mu": mu_xi,
                 "xi0": float(np.mean(xi0s)) if xi0s else float("nan")},
        inertial_number=float(inertial), v=float(v), n_disks=int(sim.disks.n),
        n_steps=int(sim.n_steps), nonconverged_steps=int(sim.nonconverged_steps),
        wall_time_s=time.perf_counter() - start, snapshot=snapshot)


def summary(result: ShearResult) -> dict:
    """The summary.json keys of INTERFACES.md plus details."""
    r = result
    return {
        "mu_c": r.mu_c, "mu_c_std": r.mu_c_std, "wall_ratio": r.wall_ratio_mean,
        "solid_fraction": r.solid_fraction_mean,
        "skeleton_solid_fraction": r.skeleton_solid_fraction_mean,
        "partial_friction": r.partial_friction, "k": r.k, "anisotropy": r.anisotropy,
        "anisotropy_strong_signed": r.anisotropy_strong,
        "anisotropy_weak_signed": r.anisotropy_weak, "xi0": r.classes["xi0"],
        "pdf_exponents": {k: {"alpha": v["alpha"], "beta": v["beta"]} for k, v in r.pdfs.items()},
        "inertial_number": r.inertial_number, "v_wall_mps": r.v, "pressure_pa": r.pressure,
        "gamma_max": float(r.gamma[-1]), "n_disks": r.n_disks, "n_steps": r.n_steps,
        "nonconverged_steps": r.nonconverged_steps, "wall_time_s": r.wall_time_s,
    }


def write_outputs(result: ShearResult, out, extra: dict | None = None) -> dict:
    """``out``/summary.json, shear.h5 (curves with ``units``) and figures/ (μ* vs γ, the force
    network of the last snapshot, the normal force PDF)."""
    import json
    from pathlib import Path

    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    data = summary(result)
    data.update(extra or {})
    r = result
    with h5py.File(out / "shear.h5", "w") as f:
        f.attrs["description"] = "slidesim periodic simple shear: curves against strain"
        for name, values, units, info in (
                ("gamma", r.gamma, "1", "cumulative shear strain x_wall/h"),
                ("mu", r.mu, "1", "μ* = −(σxy + σyx)/(σxx + σyy) from the contacts (4.4)"),
                ("wall_ratio", r.wall_ratio, "1", "τ_wall/σ_wall on the top wall"),
                ("solid_fraction", r.solid_fraction, "1", "ν (4.10)"),
                ("skeleton_solid_fraction", r.skeleton_solid_fraction, "1", "ν' (4.11)"),
                ("xi", np.array(r.classes["xi"]), "1", "force class centres f_n/⟨f_n⟩"),
                ("a_signed_xi", np.array(r.classes["a_signed"]), "1", "a'(ξ) (4.18, 4.21)"),
                ("mu_xi", np.array(r.classes["mu"]), "1", "μ*(ξ) (4.22)")):
            ds = f.create_dataset(name, data=values)
            ds.attrs["units"] = units
            ds.attrs["description"] = info
    data = finite(json.loads(json.dumps(data, default=float)))
    write_text(out / "summary.json", json.dumps(data, indent=2, allow_nan=False))

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(r.gamma, r.mu, label="μ* (contacts)")
    ax.plot(r.gamma, r.wall_ratio, alpha=0.6, label="τ/σ (top wall)")
    ax.axvspan(0.4 * r.gamma[-1], r.gamma[-1], color="0.9", label="averaged (last 60 %)")
    ax.axhline(r.mu_c, color="k", ls="--", lw=1)
    ax.set(xlabel="γ", ylabel="μ*", title=f"simple shear: μ*_c = {r.mu_c:.3f} ± {r.mu_c_std:.3f}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "figures" / "mu_gamma.png", dpi=120)
    plt.close(fig)

    snap = r.snapshot
    fig, ax = plt.subplots(figsize=(6, 6))
    x, rad = snap["x"], snap["r"]
    for k in range(len(rad)):
        ax.add_patch(plt.Circle(x[k], rad[k], fc="0.92", ec="0.7", lw=0.3))
    dd = snap["kind"] == 0
    if dd.any():
        xi = x[snap["i"][dd]]
        seg = np.stack([xi, xi - snap["branch"][dd]], axis=1)
        fn = snap["fn"][dd]
        ax.add_collection(LineCollection(seg, linewidths=3.0 * fn / fn.mean() * 0.5,
                                         colors=np.where(fn > fn.mean(), "k", "r")))
    x0, x1, y0, y1 = snap["box"]
    ax.set(xlim=(x0 - 1, x1 + 1), ylim=(y0 - 1, y1 + 1), aspect="equal",
           title="normal force network (black: strong, red: weak)")
    fig.tight_layout()
    fig.savefig(out / "figures" / "force_network.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 4))
    for name, pdf in r.pdfs.items():
        if pdf["xi"]:
            ax.semilogy(pdf["xi"], np.maximum(pdf["density"], 1e-6), "o-", ms=3,
                        label=f"{name}: α = {pdf['alpha']:.2f}, β = {pdf['beta']:.2f}")
    ax.set(xlabel="ξ = |f|/⟨|f|⟩", ylabel="P(ξ)", ylim=(1e-4, 10))
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "figures" / "force_pdfs.png", dpi=120)
    plt.close(fig)
    return data
