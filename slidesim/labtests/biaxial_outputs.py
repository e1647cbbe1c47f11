"""The outputs of a biaxial series (summary.json, biaxial.h5, figures) and the average of
several samples' results (docs/labtests.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from slidesim.io.atomic import write_text
from slidesim.io.finite_json import finite
from slidesim.labtests.mohr_coulomb import envelope_line

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.labtests.biaxial import BiaxialSeries


def write_outputs(series: BiaxialSeries, out, extra: dict | None = None) -> dict:
    """``out``/summary.json, biaxial.h5 (curves, every dataset with a ``units`` attribute) and
    figures/ (stress–strain and volumetric curves, Mohr circles with both envelopes)."""
    import json
    from pathlib import Path

    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    summary = series.summary()
    summary.update(extra or {})
    with h5py.File(out / "biaxial.h5", "w") as f:
        f.attrs["description"] = "slidesim biaxial series: curves per confining pressure"
        for k, r in enumerate(series.tests):
            g = f.create_group(f"test_{k}")
            g.attrs["pressure_pa"] = r.pressure
            for name, data, units, info in (
                    ("t", r.t, "s", "time since the start of the compression"),
                    ("eps_1", r.eps_1, "1", "major strain −(H − H0)/H0"),
                    ("eps_2", r.eps_2, "1", "minor strain −(L − L0)/L0"),
                    ("eps_q", r.eps_q, "1", "deviatoric strain ε1 − ε2"),
                    ("eps_p", r.eps_p, "1", "volumetric strain ε1 + ε2 (< 0: dilatant)"),
                    ("sigma_1", r.sigma_1, "N/m", "σ1 = F_v/⟨L⟩"),
                    ("q", r.q, "N/m", "deviator σ1 − σ2")):
                ds = g.create_dataset(name, data=data)
                ds.attrs["units"] = units
                ds.attrs["description"] = info
    json_summary = finite(json.loads(json.dumps(summary, default=float)))
    write_text(out / "summary.json", json.dumps(json_summary, indent=2, allow_nan=False))

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for r in series.tests:
        ax1.plot(r.eps_q, r.q / 1e6, label=f"p = {r.pressure / 1e6:g} MN/m")
        ax2.plot(r.eps_q, r.eps_p)
    ax1.set(xlabel="ε_q", ylabel="q = σ1 − σ2 (MN/m)", title="stress–strain")
    ax1.legend(fontsize=8)
    ax2.set(xlabel="ε_q", ylabel="ε_p (< 0 dilatant)", title="volumetric strain")
    fig.tight_layout()
    fig.savefig(out / "figures" / "stress_strain.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, env, which in ((axes[0], series.peak, "peak"), (axes[1], series.residual, "residual")):
        smax = 0.0
        for r in series.tests:
            s1 = r.sigma1_peak if which == "peak" else r.sigma1_residual
            c, rad = 0.5 * (s1 + r.pressure), 0.5 * (s1 - r.pressure)
            th = np.linspace(0, np.pi, 100)
            ax.plot((c + rad * np.cos(th)) / 1e6, rad * np.sin(th) / 1e6, color="0.4")
            smax = max(smax, s1)
        sig = np.linspace(0, smax, 10)
        ax.plot(sig / 1e6, envelope_line(env, sig) / 1e6, "r-",
                label=f"φ* = {env.phi_deg:.1f} ± {env.phi_ci95_deg:.1f}°, "
                      f"c = {env.cohesion / 1e3:.0f} ± {env.cohesion_ci95 / 1e3:.0f} kN/m")
        ax.set(xlabel="σ (MN/m)", ylabel="τ (MN/m)", title=f"Mohr circles, {which}", aspect="equal")
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out / "figures" / "mohr_circles.png", dpi=120)
    plt.close(fig)
    return json_summary


# ------------------------------------------------------------------------- several samples
@dataclass
class SeedAverage:
    """The mean over several samples (seeds) of a series' results, with the standard error of
    the mean (std/√k) and the 95 % half-width (Student's t, k − 1 dof) of each."""

    values: dict
    mean: dict
    stderr: dict
    ci95: dict
    n_seeds: int


def average_over_seeds(summaries: list[dict], keys=("phi_peak_deg", "cohesion_peak_pa",
                                                      "adhesion_pa", "phi_res_deg",
                                                      "dilatancy_deg")) -> SeedAverage:
    """Average ``BiaxialSeries.summary()`` dicts of several seeds (docs/labtests.md)."""
    from scipy import stats

    k = len(summaries)
    values = {key: [float(s[key]) if s.get(key) is not None else float("nan")
                    for s in summaries] for key in keys}
    mean = {key: float(np.nanmean(v)) for key, v in values.items()}
    std = {key: float(np.nanstd(v, ddof=1)) if k > 1 else float("nan") for key, v in values.items()}
    stderr = {key: std[key] / math.sqrt(k) for key in keys}
    tq = float(stats.t.ppf(0.975, k - 1)) if k > 1 else float("nan")
    return SeedAverage(values, mean, stderr, {key: tq * stderr[key] for key in keys}, k)
