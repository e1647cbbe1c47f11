"""Figures and numbers of the reproduction study from calibration/results/*.json.

    python -m calibration.figures      # writes docs/figures/labtests/*.png and
                                       # calibration/results/analysis.json, prints the tables
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from scipy import optimize, stats

RESULTS = Path(__file__).parent / "results"
FIGURES = Path(__file__).parent.parent / "docs" / "figures" / "labtests"


def _save(fig, name: str) -> None:
    """Lay out, write FIGURES/name at 110 dpi and close."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(FIGURES / name, dpi=110)
    plt.close(fig)


KEYS = ("phi_peak_deg", "cohesion_peak_pa", "adhesion_pa", "phi_res_deg", "dilatancy_deg")


def _load(group):
    p = RESULTS / f"{group}.json"
    d = json.loads(p.read_text()) if p.exists() else {}
    return {k: v for k, v in d.items() if "failed" not in v}, {k: v for k, v in d.items()
                                                                  if "failed" in v}


def seed_stats(entries: list[dict]) -> dict:
    """mean, std, 95 % half-width (t, k − 1 dof) over seeds of each key, and the mean wall time."""
    out = {"n_seeds": len(entries)}
    k = len(entries)
    tq = stats.t.ppf(0.975, k - 1) if k > 1 else float("nan")
    for key in KEYS:
        v = np.array([e[key] if e.get(key) is not None else np.nan for e in entries], float)
        sd = float(np.nanstd(v, ddof=1)) if k > 1 else float("nan")
        out[key] = {"mean": float(np.nanmean(v)), "std": sd, "ci95": float(tq * sd / math.sqrt(k)),
                    "values": v.tolist()}
    out["series_wall_time_s"] = float(np.mean([e["series_wall_time_s"] for e in entries]))
    return out


def _group_by(data: dict, prefix_of) -> dict:
    groups: dict = {}
    for name, e in data.items():
        groups.setdefault(prefix_of(name), []).append(e)
    return groups


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    FIGURES.mkdir(parents=True, exist_ok=True)
    analysis: dict = {}

    # ---- table 5.1
    t51, _ = _load("table51")
    groups = _group_by(t51, lambda n: n.split("_seed")[0])
    analysis["table51"] = {g: seed_stats(v) for g, v in groups.items()}
    if "low_p" in groups:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        e = groups["low_p"][0]
        for c, t in zip(e["curves"], e["tests"]):
            axes[0].plot(c["eps_q"], c["q_over_p"], lw=0.8, label=f"p = {t['pressure_pa'] / 1e6:g} MN/m")
            axes[1].plot(c["eps_q"], c["eps_p"], lw=0.8)
        axes[0].set(xlabel="ε_q", ylabel="q / p", title="μ_s 0.3, μ_r 0.1, σ_a 100 kN/m (seed 1)")
        axes[0].legend(fontsize=7)
        axes[1].set(xlabel="ε_q", ylabel="ε_p (< 0 dilatant)")
        _save(fig, "table51_curves.png")

    # ---- σ_a: friction angles independent of σ_a, A* ∝ σ_a
    sa, _ = _load("sigma_a")
    for name, e in t51.items():
        if name.startswith("low_p"):
            sa[f"sa100000_{name.split('_', 2)[2]}"] = e
    by_sa = _group_by(sa, lambda n: float(n.split("_seed")[0][2:]))
    if by_sa:
        rows = {s: seed_stats(v) for s, v in sorted(by_sa.items())}
        analysis["sigma_a"] = {f"{s:g}": r for s, r in rows.items()}
        s_a = np.array(sorted(rows))
        a_star = np.array([rows[s]["adhesion_pa"]["mean"] for s in s_a])
        a_ci = np.array([rows[s]["adhesion_pa"]["ci95"] for s in s_a])
        # A* = β σ_a through the origin, and the free linear fit for R²
        beta = float(np.sum(s_a * a_star) / np.sum(s_a**2))
        lin = stats.linregress(s_a, a_star)
        phis = np.array([rows[s]["phi_peak_deg"]["mean"] for s in s_a])
        phir = np.array([rows[s]["phi_res_deg"]["mean"] for s in s_a])
        analysis["sigma_a_fit"] = {"beta": beta, "slope": float(lin.slope),
                                   "intercept_pa": float(lin.intercept),
                                   "r_squared": float(lin.rvalue**2),
                                   "phi_peak_spread_deg": float(np.ptp(phis)),
                                   "phi_res_spread_deg": float(np.ptp(phir))}
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        axes[0].errorbar(s_a / 1e3, a_star / 1e3, yerr=a_ci / 1e3, fmt="o", capsize=3,
                         label="measured (mean ± 95 %, 3 seeds)")
        xs = np.linspace(0, s_a.max(), 10)
        axes[0].plot(xs / 1e3, beta * xs / 1e3, "r-", label=f"A* = {beta:.2f} σ_a (R² of free fit "
                                                              f"{lin.rvalue**2:.2f})")
        axes[0].plot(xs / 1e3, 1.4 * xs / 1e3, "k--", label="thesis A* = 1.4 σ_a (3.15)")
        axes[0].set(xlabel="σ_a (kN/m)", ylabel="A* (kN/m)", title="adhesion, p = 0.1–1.6 MN/m")
        axes[0].legend(fontsize=7)
        for key, lab in (("phi_peak_deg", "φ*_P"), ("phi_res_deg", "φ*_R")):
            axes[1].errorbar(s_a / 1e3, [rows[s][key]["mean"] for s in s_a],
                             yerr=[rows[s][key]["ci95"] for s in s_a], fmt="o-", capsize=3, label=lab)
        axes[1].set(xlabel="σ_a (kN/m)", ylabel="angle (°)", title="friction angles against σ_a")
        axes[1].legend(fontsize=8)
        _save(fig, "adhesion_sigma_a.png")

    # ---- φ*_R(μ_s), eq. 3.10: every stored series (seeds 1–3) is one point of the fit
    mu, failed = _load("mu_s")
    analysis["mu_s_failed"] = {k: v["failed"][:160] for k, v in failed.items()}
    if mu:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        analysis["mu_s"] = {}
        colours = {0.0: "C0", 0.1: "C1"}
        for mu_r in sorted({e["mu_r"] for e in mu.values()}):
            es = [e for e in mu.values() if e["mu_r"] == mu_r]
            phs = np.array([math.degrees(math.atan(e["mu_s"])) for e in es])
            phr = np.array([e["phi_res_deg"] for e in es])
            php = np.array([e["phi_peak_deg"] for e in es])
            col = colours.get(mu_r, None)
            per = {}
            for f_s in sorted(set(phs.round(6))):
                sel = np.isclose(phs, f_s)
                per[f"{math.tan(math.radians(f_s)):.3g}"] = {
                    "phi_s_deg": float(f_s), "n_seeds": int(sel.sum()),
                    "phi_res_deg": float(phr[sel].mean()), "phi_peak_deg": float(php[sel].mean()),
                    "phi_res_std": float(phr[sel].std(ddof=1)) if sel.sum() > 1 else float("nan"),
                    "phi_peak_std": float(php[sel].std(ddof=1)) if sel.sum() > 1 else float("nan"),
                    "phi_res_values": phr[sel].tolist()}
            xs = np.array([v["phi_s_deg"] for v in per.values()])
            ax.errorbar(xs, [v["phi_res_deg"] for v in per.values()],
                        yerr=[v["phi_res_std"] for v in per.values()], fmt="o", color=col,
                        capsize=3, label=f"φ*_R, μ_r = {mu_r:g} (mean ± std over seeds)")
            ax.plot(xs, [v["phi_peak_deg"] for v in per.values()], "x", color=col,
                    label=f"φ*_P, μ_r = {mu_r:g} (mean)")
            fit = {"points": per, "n_series": len(es)}
            try:
                popt, pcov = optimize.curve_fit(
                    lambda f, a, b, c: a + (b - a) * (1 - np.exp(-c * f)), phs, phr,
                    p0=(7.0, 25.0, 0.1), bounds=([0.0, 0.0, 0.0], [90.0, 90.0, 2.0]), maxfev=10000)
                p0, pinf, alpha = popt
                err = np.sqrt(np.diag(pcov))
                fs = np.linspace(0, max(phs.max(), 40), 100)
                ax.plot(fs, p0 + (pinf - p0) * (1 - np.exp(-alpha * fs)), "-", color=col,
                        label=f"3.10: φ*₀ {p0:.1f}±{err[0]:.1f}°, φ*_∞ {pinf:.1f}±{err[1]:.1f}°, "
                              f"α {alpha:.3f}±{err[2]:.3f}/°")
                resid = phr - (p0 + (pinf - p0) * (1 - np.exp(-alpha * phs)))
                fit.update({"phi0_deg": float(p0), "phi_inf_deg": float(pinf),
                            "alpha_per_deg": float(alpha), "phi0_se": float(err[0]),
                            "phi_inf_se": float(err[1]), "alpha_se": float(err[2]),
                            "rms_residual_deg": float(np.sqrt(np.mean(resid**2)))})
            except (RuntimeError, ValueError) as exc:
                fit["fit_error"] = str(exc)
            analysis["mu_s"][f"{mu_r:g}"] = fit
        # the thesis (fig. 3.9, μ_r = 0, as quoted in tests/labtests/test_reproduction.py)
        ax.plot([0.0, math.degrees(math.atan(0.1)), math.degrees(math.atan(0.5))], [7, 15, 24],
                "k*", ms=9, label="thesis ≈ 7°, 15°, 24° (μ_s 0, 0.1, 0.5; μ_r 0)")
        ax.set(xlabel="φ_s = atan μ_s (°)", ylabel="friction angle (°)",
               title="σ_a = 0, p = 1, 2, 4 MN/m, 400 disks, seeds 1–3")
        ax.legend(fontsize=6)
        _save(fig, "residual_friction_mu_s.png")

    # ---- shear
    sh, _ = _load("shear")
    if sh:
        fig, ax = plt.subplots(figsize=(6, 4))
        analysis["shear"] = {}
        for name, e in sh.items():
            ax.plot(e["gamma"], e["mu"], lw=0.8, label=f"μ_s {e['mu_s']:g}, μ_r {e['mu_r']:g}: "
                                                          f"μ*_c = {e['mu_c']:.3f}")
            analysis["shear"][name] = {k: e[k] for k in ("mu_c", "mu_c_std", "wall_ratio",
                                                         "solid_fraction", "skeleton_solid_fraction",
                                                         "wall_time_s", "inertial_number")}
        ax.axvspan(0.8, 2.0, color="0.92")
        ax.set(xlabel="γ", ylabel="μ*", title="simple shear, σ = 1 MN/m, 400 disks")
        ax.legend(fontsize=7)
        _save(fig, "shear_mu_gamma.png")

    # ---- protocol: speed against error
    analysis["protocol"] = protocol_analysis(groups.get("low_p", []))
    analysis["reproduction"] = reproduction_analysis(plt)
    analysis["peak_protocol"] = peak_protocol_analysis(plt)
    (RESULTS / "analysis.json").write_text(json.dumps(analysis, indent=1, default=float))
    print(json.dumps(analysis["reproduction"], indent=1,
                     default=lambda x: round(x, 4) if isinstance(x, float) else str(x))[:12000])
    print(json.dumps({k: v for k, v in analysis.items() if k != "protocol"}, indent=1,
                     default=lambda x: round(x, 3))[:6000])
    protocol_table(analysis["protocol"])
    protocol_figure(analysis["protocol"], plt)
    peak_protocol_table(analysis["peak_protocol"])


def _ci(values) -> dict:
    """mean, std, 95 % half-width (Student's t, k − 1 dof) of a list of per-seed values."""
    v = np.asarray(values, float)
    k = len(v)
    sd = float(np.std(v, ddof=1)) if k > 1 else float("nan")
    tq = float(stats.t.ppf(0.975, k - 1)) if k > 1 else float("nan")
    return {"values": v.tolist(), "n": k, "mean": float(v.mean()) if k else float("nan"),
            "std": sd, "ci95": tq * sd / math.sqrt(k) if k > 1 else float("nan")}


def seeds_for(rel: float, mean: float, std: float, start: int = 2) -> int:
    """Smallest k with t(0.975, k − 1) · std/√k ≤ rel · |mean|: the seeds a mean needs to be
    within ``rel`` (95 %) when one seed scatters by ``std``."""
    for k in range(start, 1000):
        if stats.t.ppf(0.975, k - 1) * std / math.sqrt(k) <= rel * abs(mean):
            return k
    return 1000


def _mobilised_deg(curve, from_eps_q=0.05) -> float:
    """Friction angle of the mean q/p over ε_q ≥ ``from_eps_q`` of a stored curve."""
    q = np.asarray(curve["q_over_p"])[np.asarray(curve["eps_q"]) >= from_eps_q].mean()
    return math.degrees(math.asin(q / (q + 2.0)))


REPRO_KEYS = (("phi_peak_deg", 1.0, "φ*_P (°)"), ("cohesion_peak_pa", 1e3, "c (kN/m)"),
              ("phi_res_deg", 1.0, "φ*_R (°)"), ("adhesion_pa", 1e3, "A* (kN/m)"))


def reproduction_analysis(plt) -> dict:
    """After the membrane fix: membrane comparison, sweep cap, table 5.1 at the reproduction
    protocol (mean ± 95 % over seeds), the seeds c needs for 10 %, A*(σ_a) and β, μ_s = 0."""
    out: dict = {}
    # envelope − column, paired on the same samples (default solver settings)
    env, efail = _load("membrane")
    col = {**{f"n400_seed{e['seed']}": e for k, e in _load("protocol_solver")[0].items()
              if k.startswith("default_")},
           **{f"n{e['n']}_seed{e['seed']}": e for k, e in _load("protocol_size")[0].items()
              if k.startswith("n800_")}}
    out["membrane"] = {"failed": list(efail)}
    for n in (400, 800):
        rows = [(e, col.get(f"n{n}_seed{e['seed']}")) for e in env.values() if e["n"] == n]
        rows = [(a, b) for a, b in rows if b is not None]
        if not rows:
            continue
        out["membrane"][f"n{n}"] = {
            "seeds": [a["seed"] for a, _ in rows],
            "cpu_s_envelope": float(np.mean([_cpu(a) for a, _ in rows])),
            "cpu_s_column": float(np.mean([_cpu(b) for _, b in rows])),
            **{k: {"envelope": _ci([a[k] for a, _ in rows]), "column": _ci([b[k] for _, b in rows]),
                   "envelope_minus_column": _ci([a[k] - b[k] for a, b in rows])}
               for k, _, _ in REPRO_KEYS}}
    # the sweep cap at tolerance 1e-4 (and 1e-5), n = 800, seed 1
    sw, swfail = _load("sweeps")
    out["sweeps"] = {"failed": {k: v["failed"][:160] for k, v in swfail.items()}}
    for name, e in sw.items():
        out["sweeps"][name] = {
            "tolerance": e["tolerance"], "max_sweeps": e["max_sweeps"], "cpu_s": _cpu(e),
            "sweeps_mean": float(np.mean([t["sweeps_mean"] for t in e["tests"]])),
            "at_cap_per_test": float(np.mean([t["sweeps_at_cap"] for t in e["tests"]])),
            "steps_per_test": float(np.mean([t["n_steps"] for t in e["tests"]])),
            "residual_median": float(np.median([t["residual_median"] for t in e["tests"]])),
            **{k: e[k] for k, _, _ in REPRO_KEYS}}
    # table 5.1 at the reproduction protocol
    tt, ttfail = _load("table51_tight")
    out["table51_tight"] = {"failed": {k: v["failed"][:160] for k, v in ttfail.items()}}
    if tt:
        es = sorted(tt.values(), key=lambda e: e["seed"])
        row = {"seeds": [e["seed"] for e in es], "n": es[0]["n"],
               "tolerance": es[0]["tolerance"], "max_sweeps": es[0]["max_sweeps"],
               "membrane": es[0]["membrane"],
               "cpu_s": _ci([_cpu(e) for e in es]),
               "retries": int(sum(e.get("retries", 0) for e in es)),
               "at_cap_fraction": float(np.mean([t["sweeps_at_cap"] / t["n_steps"]
                                                  for e in es for t in e["tests"]])),
               **{k: _ci([e[k] for e in es]) for k, _, _ in REPRO_KEYS}}
        c = row["cohesion_peak_pa"]
        if c["n"] > 1:
            row["seeds_for_c_within_10pct_of_mean"] = seeds_for(0.1, c["mean"], c["std"])
            row["seeds_for_c_within_10pct_of_88kN"] = seeds_for(0.1, 88e3, c["std"])
            phi = row["phi_peak_deg"]
            row["seeds_for_phi_peak_within_1deg"] = seeds_for(1.0 / max(abs(phi["mean"]), 1e-9),
                                                              phi["mean"], phi["std"])
        out["table51_tight"]["row"] = row
    # table 5.1 a decade tighter (tolerance 1e-5, ≤ 1000 sweeps), paired with table51_tight
    # on the same samples: how far the reproduction protocol is from solver convergence
    cv, cvfail = _load("table51_converged")
    out["table51_converged"] = {"failed": {k: v["failed"][:160] for k, v in cvfail.items()}}
    pairs = sorted(((e, tt.get(f"n{e['n']}_seed{e['seed']}")) for e in cv.values()),
                   key=lambda ab: ab[0]["seed"])
    pairs = [(a, b) for a, b in pairs if b is not None]
    if pairs:
        out["table51_converged"]["row"] = {
            "seeds": [a["seed"] for a, _ in pairs], "n": pairs[0][0]["n"],
            "tolerance": pairs[0][0]["tolerance"], "max_sweeps": pairs[0][0]["max_sweeps"],
            "cpu_s": _ci([_cpu(a) for a, _ in pairs]),
            "sweeps_mean": float(np.mean([t["sweeps_mean"] for a, _ in pairs
                                          for t in a["tests"]])),
            "at_cap_fraction": float(np.mean([t["sweeps_at_cap"] / t["n_steps"]
                                              for a, _ in pairs for t in a["tests"]])),
            "residual_median": float(np.median([t["residual_median"] for a, _ in pairs
                                                for t in a["tests"]])),
            **{k: {"converged": _ci([a[k] for a, _ in pairs]),
                   "reproduction": _ci([b[k] for _, b in pairs]),
                   "converged_minus_reproduction": _ci([a[k] - b[k] for a, b in pairs])}
               for k, _, _ in REPRO_KEYS}}
    out["tolerance_limit"] = tolerance_ladder_analysis()
    # A*(σ_a) at the reproduction protocol: β through the origin over the per-seed values
    be, befail = _load("beta")
    out["beta"] = {"failed": {k: v["failed"][:160] for k, v in befail.items()}}
    pts = [(e["sigma_a_pa"], e["adhesion_pa"], e["seed"]) for e in list(be.values())
           + list(tt.values())]
    if be:
        by_sa: dict = {}
        for sa, a, seed in pts:
            by_sa.setdefault(sa, []).append(a)
        out["beta"]["by_sigma_a"] = {f"{sa:g}": _ci(v) for sa, v in sorted(by_sa.items())}
        sa_arr = np.array([q[0] for q in pts])
        a_arr = np.array([q[1] for q in pts])
        beta = float(np.sum(sa_arr * a_arr) / np.sum(sa_arr**2))
        resid = a_arr - beta * sa_arr
        dof = len(a_arr) - 1
        se = float(np.sqrt(np.sum(resid**2) / dof / np.sum(sa_arr**2))) if dof > 0 else float("nan")
        lin = stats.linregress(sa_arr, a_arr) if len(set(sa_arr)) > 1 else None
        out["beta"].update({
            "beta": beta, "beta_se": se,
            "beta_ci95": float(stats.t.ppf(0.975, dof) * se) if dof > 0 else float("nan"),
            "n_series": int(len(a_arr)),
            "free_fit": None if lin is None else {"slope": float(lin.slope),
                                                  "intercept_pa": float(lin.intercept),
                                                  "r_squared": float(lin.rvalue**2)},
            "phi_peak_by_sigma_a": {f"{sa:g}": _ci([e["phi_peak_deg"] for e in
                                                   list(be.values()) + list(tt.values())
                                                   if e["sigma_a_pa"] == sa])
                                    for sa in sorted(by_sa)}})
    # μ_s = 0 with the envelope membrane
    mz, mzfail = _load("mu_s_envelope")
    out["mu_s_envelope"] = {"failed": {k: v["failed"][:160] for k, v in mzfail.items()}}
    for mu_r in (0.0, 0.1):
        for ms in (0.0, 0.3):
            es = [e for e in mz.values() if e["mu_r"] == mu_r and e["mu_s"] == ms]
            if es:
                out["mu_s_envelope"][f"mur{mu_r:g}_mus{ms:g}"] = {
                    "seeds": [e["seed"] for e in es],
                    "retries": int(sum(e.get("retries", 0) for e in es)),
                    "phi_res_deg": _ci([e["phi_res_deg"] for e in es]),
                    "phi_peak_deg": _ci([e["phi_peak_deg"] for e in es]),
                    # q/p oscillates strongly at μ_s = 0: the mean over ε_q ≥ 0.05 of the test
                    # at the first pressure, sin φ = q/(q + 2p), is the steadier measure
                    "phi_mobilised_deg": _ci([_mobilised_deg(e["curves"][0]) for e in es])}
    # figure: table 5.1 per seed at the reproduction protocol against the targets
    if tt:
        row = out["table51_tight"]["row"]
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
        targets = {"phi_peak_deg": (38.5, 3.0), "cohesion_peak_pa": (88e3, 0.3 * 88e3),
                   "phi_res_deg": (26.2, None)}
        for ax, (k, sc, lab) in zip(axes, REPRO_KEYS[:3]):
            d = row[k]
            ax.plot(row["seeds"], np.array(d["values"]) / sc, "o", label="one series per seed")
            ax.axhline(d["mean"] / sc, color="C0", lw=1)
            ax.axhspan((d["mean"] - d["ci95"]) / sc, (d["mean"] + d["ci95"]) / sc, color="C0",
                       alpha=0.2, label=f"mean ± 95 %: {d['mean'] / sc:.1f} ± {d['ci95'] / sc:.1f}")
            tv, tw = targets[k]
            ax.axhline(tv / sc, color="k", ls="--", lw=1, label=f"table 5.1: {tv / sc:g}")
            if tw is not None:
                ax.axhspan((tv - tw) / sc, (tv + tw) / sc, color="0.85", alpha=0.5,
                           label="target range")
            ax.set(xlabel="seed", ylabel=lab)
            ax.legend(fontsize=6)
        fig.suptitle(f"table 5.1 at n = {row['n']}, tolerance {row['tolerance']:g}, "
                     f"{row['membrane']} membrane", fontsize=9)
        _save(fig, "table51_reproduction.png")
    if be:
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for sa, a, seed in pts:
            ax.plot(sa / 1e3, a / 1e3, "o", color="C0", ms=4)
        bs = out["beta"]["by_sigma_a"]
        sas = np.array([float(k) for k in bs])
        ax.errorbar(sas / 1e3, [bs[k]["mean"] / 1e3 for k in bs],
                    yerr=[bs[k]["ci95"] / 1e3 for k in bs], fmt="s", color="C1", capsize=3,
                    label="mean ± 95 % over seeds")
        xs = np.linspace(0, sas.max(), 10)
        b = out["beta"]
        ax.plot(xs / 1e3, b["beta"] * xs / 1e3, "r-",
                label=f"A* = β σ_a, β = {b['beta']:.2f} ± {b['beta_ci95']:.2f}")
        ax.plot(xs / 1e3, 1.4 * xs / 1e3, "k--", label="thesis β ≈ 1.4")
        ax.set(xlabel="σ_a (kN/m)", ylabel="A* (kN/m)",
               title="A*(σ_a) at the reproduction protocol")
        ax.legend(fontsize=7)
        _save(fig, "beta_reproduction.png")
    return out


def tolerance_ladder_analysis(group: str = "tolerance_limit", extrapolate: bool = True,
                              n: int | None = None) -> dict:
    """A tolerance ladder (``tolerance_limit``: n = 400; ``peak_ladder``: the cemented peak at
    n = 1600): per rung (tolerance, max_sweeps; loosest first, then the smaller cap), the
    values over the seeds every rung has, the paired change from the rung before, and (if
    ``extrapolate``) per seed an Aitken (geometric) extrapolation of c and φ*_P to zero
    tolerance from the last three rungs, a decade apart."""
    entries, failed = _load(group)
    if n is not None:
        entries = {k: e for k, e in entries.items() if e["n"] == n}
    out: dict = {"failed": {k: v["failed"][:160] for k, v in failed.items()}, "rungs": []}
    rungs = sorted({(e["tolerance"], e["max_sweeps"]) for e in entries.values()},
                   key=lambda rung: (-rung[0], rung[1]))
    by_rung = {rung: {e["seed"]: e for e in entries.values()
                      if (e["tolerance"], e["max_sweeps"]) == rung} for rung in rungs}
    seeds = sorted(set.intersection(*(set(v) for v in by_rung.values()))) if rungs else []
    previous = None
    for rung in rungs:
        row = by_rung[rung]
        tests = [t for seed in seeds for t in row[seed]["tests"]]
        out["rungs"].append({
            "tolerance": rung[0], "max_sweeps": rung[1], "seeds": seeds,
            "cpu_s": _ci([_cpu(row[seed]) for seed in seeds]),
            "sweeps_mean": float(np.mean([t["sweeps_mean"] for t in tests])) if tests else None,
            "at_cap_fraction": float(np.mean([t["sweeps_at_cap"] / t["n_steps"]
                                              for t in tests])) if tests else None,
            **{k: _ci([row[seed][k] for seed in seeds]) for k, _, _ in REPRO_KEYS},
            **({f"{k}_change": _ci([row[seed][k] - previous[seed][k] for seed in seeds])
                for k, _, _ in REPRO_KEYS} if previous is not None else {})})
        previous = row
    if extrapolate and len(rungs) >= 3 and seeds:
        limit = {}
        for k in ("cohesion_peak_pa", "phi_peak_deg"):
            per_seed, ratios = [], []
            for seed in seeds:
                x0, x1, x2 = (by_rung[rung][seed][k] for rung in rungs[-3:])
                d1, d2 = x1 - x0, x2 - x1
                # geometric decay of the change per decade: x∞ = x2 + d2 ρ / (1 − ρ), ρ = d2/d1
                ratio = d2 / d1 if d1 != 0 else float("inf")
                ratios.append(ratio)
                # None where the changes do not shrink: no limit can be read from three rungs
                per_seed.append(x2 + d2 * ratio / (1 - ratio) if abs(ratio) < 1 else None)
            limit[k] = {"per_seed": per_seed, "ratio_per_decade": ratios}
        out["extrapolated"] = limit
    return out


def _cpu(e):
    """CPU time of one series, s (≈ its wall time on a free core); the table-5.1 series predate
    the CPU timer and were timed by wall clock on a free machine."""
    return e.get("series_cpu_time_s", e["series_wall_time_s"])


def protocol_analysis(default_entries: list[dict]) -> dict:
    """Errors of φ*_P and c (and φ*_R) of one series against the tightest affordable reference.

    solver: n = 400, the same samples (seeds) for every variant: error of a seed = its value
      minus the reference's value *on the same seed* (paired: the discretisation error, the
      sample scatter cancels); reported: mean and max |error| over the seeds.
    size: one new sample per (n, seed): error of a seed = its value minus the mean of the
      reference n = 1600 (includes the sample-to-sample scatter, which is what one series at
      that n gets wrong); reported: bias of the mean, RMS and max |error| over the seeds.
    cost: CPU time of one 5-pressure series (mean over seeds), the sample preparation apart.
    """
    out: dict = {"solver": {}, "size": {}, "failed": {}}
    keys = ("phi_peak_deg", "cohesion_peak_pa", "phi_res_deg")
    sol, sfail = _load("protocol_solver")
    siz, zfail = _load("protocol_size")
    out["failed"] = {k: v["failed"][:160] for k, v in {**sfail, **zfail}.items()}
    by = _group_by(sol, lambda n: n.split("_seed")[0])
    ref = {e["seed"]: e for e in by.get("ref_I0.002_tol0.0001", [])}
    # the table-5.1 series were made on samples of an earlier make_sample (fixed Δt 5e-3 s
    # instead of 0.1 T): the same seed, a different sample. Their difference from the default
    # rerun on the current samples is a sample-to-sample difference, kept for the record.
    old = {e["seed"]: e for e in default_entries}
    out["default_rerun_minus_table51_deg"] = {
        s: e["phi_peak_deg"] - old[s]["phi_peak_deg"] for s, e in
        ((e["seed"], e) for e in by.get("default", [])) if s in old}
    for name, entries in by.items():
        row = {"n_seeds": len(entries), "seeds": sorted(e["seed"] for e in entries),
               "cpu_s": float(np.mean([_cpu(e) for e in entries])),
               "wall_s": float(np.mean([e["series_wall_time_s"] for e in entries])),
               "steps_per_test": float(np.mean([t["n_steps"] for e in entries for t in e["tests"]])),
               "nonconverged_per_test": float(np.mean([t["nonconverged_steps"] for e in entries
                                                       for t in e["tests"]]))}
        for k in keys:
            vals = np.array([e[k] for e in entries], float)
            row[k] = {"values": vals.tolist(), "mean": float(vals.mean())}
            paired = [e[k] - ref[e["seed"]][k] for e in entries if e["seed"] in ref]
            if paired:
                row[k].update({"paired_errors": paired, "mean_error": float(np.mean(paired)),
                               "max_abs_error": float(np.max(np.abs(paired)))})
        out["solver"][name] = row
    sizes = _group_by(siz, lambda n: n.split("_seed")[0])
    # n = 400: the default rerun on the current samples (table 5.1's series if not run yet)
    sizes["n400"] = list(by.get("default", [])) or list(default_entries)
    refn = sizes.get("n1600", [])
    for name, entries in sorted(sizes.items(), key=lambda kv: int(kv[0][1:])):
        if not entries:
            continue
        row = {"n_seeds": len(entries), "seeds": sorted(e["seed"] for e in entries),
               "n": int(name[1:]), "cpu_s": float(np.mean([_cpu(e) for e in entries])),
               "sample_cpu_s": float(np.mean([e.get("sample_cpu_time_s", np.nan) for e in entries])),
               "steps_per_test": float(np.mean([t["n_steps"] for e in entries for t in e["tests"]]))}
        for k in keys:
            vals = np.array([e[k] for e in entries], float)
            row[k] = {"values": vals.tolist(), "mean": float(vals.mean()),
                      "std": float(vals.std(ddof=1)) if len(vals) > 1 else float("nan")}
            if refn:
                r = float(np.mean([e[k] for e in refn]))
                err = vals - r
                row[k].update({"reference_mean": r, "bias": float(err.mean()),
                               "rms_error": float(np.sqrt(np.mean(err**2))),
                               "max_abs_error": float(np.max(np.abs(err)))})
        out["size"][name] = row
    # tolerance 1e-4 at n = 800, 1600: paired with the same n and seeds at tolerance 1e-3, and
    # the tightest reference of all (n = 1600, tolerance 1e-4) for every protocol
    com, cfail = _load("protocol_combined")
    out["failed"].update({k: v["failed"][:160] for k, v in cfail.items()})
    cby = _group_by(com, lambda n: n.split("_seed")[0])
    out["combined"] = {}
    for name, entries in cby.items():
        same = {e["seed"]: e for e in sizes.get(name.split("_")[0], [])}
        row = {"n_seeds": len(entries), "seeds": sorted(e["seed"] for e in entries),
               "cpu_s": float(np.mean([_cpu(e) for e in entries])),
               "nonconverged_per_test": float(np.mean([t["nonconverged_steps"] for e in entries
                                                       for t in e["tests"]]))}
        for k in keys:
            vals = np.array([e[k] for e in entries], float)
            paired = [same[e["seed"]][k] - e[k] for e in entries if e["seed"] in same]
            row[k] = {"values": vals.tolist(), "mean": float(vals.mean()),
                      "tol1e-3_minus_tol1e-4": paired}
        out["combined"][name] = row
    # two references: n = 1600 at the default tolerance (5 seeds: the sample scatter averaged
    # out) and n = 1600 at tolerance 1e-4 (the tightest affordable, fewer seeds)
    cands = {**{f"n400 {k}": v for k, v in by.items()},
             **{f"{k} tol0.001": v for k, v in sizes.items() if k != "n400"},
             **dict(cby.items())}
    # the envelope-membrane runs: the membrane group (default solver settings) and the
    # reproduction protocol itself (table51_tight), the reference of the third comparison
    env = _group_by(_load("membrane")[0], lambda n: "envelope " + n.split("_")[1])
    tight = list(_load("table51_tight")[0].values())
    cands.update({k: v for k, v in env.items()})
    if tight:
        cands["envelope n1600 tol0.0001"] = tight
    for label, ref_name, ref_entries in (("vs_reference", "n1600 tol0.001", refn),
                                         ("vs_tight_reference", "n1600_tol0.0001",
                                          cby.get("n1600_tol0.0001", [])),
                                         ("vs_envelope_reference",
                                          "envelope n1600 tol0.0001 (table51_tight)", tight)):
        out[label] = {}
        if not ref_entries:
            continue
        rmean = {k: float(np.mean([e[k] for e in ref_entries])) for k in keys}
        out[label + "_def"] = {"name": ref_name, "seeds": sorted(e["seed"] for e in ref_entries),
                               **rmean}
        for name, entries in cands.items():
            row = {"n_seeds": len(entries), "cpu_s": float(np.mean([_cpu(e) for e in entries])),
                   "wall_s": float(np.mean([e["series_wall_time_s"] for e in entries])),
                   "sample_cpu_s": float(np.mean([e.get("sample_cpu_time_s", np.nan)
                                                  for e in entries]))}
            for k in keys:
                err = np.array([e[k] for e in entries], float) - rmean[k]
                row[k] = {"bias": float(err.mean()), "rms": float(np.sqrt(np.mean(err**2))),
                          "max_abs": float(np.max(np.abs(err))),
                          "std": float(np.std(err, ddof=1)) if len(err) > 1 else float("nan")}
            out[label][name] = row
    out["reference"] = out.get("vs_reference_def", {})
    return out


def protocol_table(pa: dict) -> None:
    def f(row, k, scale=1.0, fmt="{:.1f}"):
        d = row[k]
        vals = ", ".join(fmt.format(v / scale) for v in d["values"])
        err = d.get("mean_error", d.get("bias"))
        mx = d.get("max_abs_error")
        e = "" if err is None else f" | {fmt.format(err / scale)} / {fmt.format(mx / scale)}"
        return f"{vals}{e}"

    print("| solver variant (n = 400) | seeds | CPU s | steps/test | non-conv./test | φ*_P per seed "
          "| Δφ*_P mean / max | c per seed (kN/m) | Δc mean / max | φ*_R per seed | Δφ*_R mean / max |")
    for name, r in pa["solver"].items():
        print(f"| {name} | {r['n_seeds']} | {r['cpu_s']:.1f} | {r['steps_per_test']:.0f} | "
              f"{r['nonconverged_per_test']:.1f} | {f(r, 'phi_peak_deg')} | "
              f"{f(r, 'cohesion_peak_pa', 1e3, '{:.0f}')} | {f(r, 'phi_res_deg')} |")
    print("| size | seeds | CPU s | sample CPU s | steps/test | φ*_P per seed | bias / max | "
          "c per seed (kN/m) | bias / max | φ*_R per seed | bias / max |")
    for name, r in pa["size"].items():
        print(f"| {name} | {r['n_seeds']} | {r['cpu_s']:.1f} | {r['sample_cpu_s']:.1f} | "
              f"{r['steps_per_test']:.0f} | {f(r, 'phi_peak_deg')} | "
              f"{f(r, 'cohesion_peak_pa', 1e3, '{:.0f}')} | {f(r, 'phi_res_deg')} |")
    for name, r in pa.get("combined", {}).items():
        print(f"combined {name}: seeds {r['seeds']}, CPU {r['cpu_s']:.0f} s, non-conv./test "
              f"{r['nonconverged_per_test']:.0f}; " + "; ".join(
                  f"{k} {[round(v / (1e3 if 'pa' in k else 1), 1) for v in r[k]['values']]} "
                  f"(tol1e-3 − tol1e-4: {[round(v / (1e3 if 'pa' in k else 1), 1) for v in r[k]['tol1e-3_minus_tol1e-4']]})"
                  for k in ("phi_peak_deg", "cohesion_peak_pa")))
    for label in ("vs_reference", "vs_tight_reference", "vs_envelope_reference"):
        ref = pa.get(label + "_def", {})
        if "phi_peak_deg" not in ref:
            continue
        print(f"reference {ref['name']} seeds {ref['seeds']}: φ*_P {ref['phi_peak_deg']:.2f}°, "
              f"c {ref['cohesion_peak_pa'] / 1e3:.1f} kN/m, φ*_R {ref['phi_res_deg']:.2f}°")
        print("| protocol | seeds | CPU s / series | wall s (loaded) | φ*_P bias / RMS / max (°) | "
              "c bias / RMS / max (kN/m) | φ*_R bias / RMS / max (°) |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for name, r in sorted(pa[label].items(), key=lambda kv: kv[1]["cpu_s"]):
            cells = []
            for k, sc in (("phi_peak_deg", 1), ("cohesion_peak_pa", 1e3), ("phi_res_deg", 1)):
                d = r[k]
                cells.append(f"{d['bias'] / sc:+.1f} / {d['rms'] / sc:.1f} / {d['max_abs'] / sc:.1f}")
            print(f"| {name} | {r['n_seeds']} | {r['cpu_s']:.0f} | {r['wall_s']:.0f} | "
                  + " | ".join(cells) + " |")
    print("default rerun − table51 (°):", pa.get("default_rerun_minus_table51_deg"))
    print("failed:", pa["failed"])


def protocol_figure(pa: dict, plt) -> None:
    """Row 1: error of one series against the tightest reference (marker RMS over seeds, bar
    up to the largest); row 2: the paired n = 400 discretisation error (same samples)."""
    if not pa.get("vs_reference") and not pa["solver"]:
        return
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    quant = (("phi_peak_deg", 1.0, "φ*_P (°)", 1.0, "budget 1°"),
             ("cohesion_peak_pa", 1e3, "c (kN/m)", 8.8, "budget 10 % of 88 kN/m"))
    ref = pa.get("reference", {})
    for col, (key, scale, lab, budget, blab) in enumerate(quant):
        ax = axes[0, col]
        for name, r in pa.get("vs_reference", {}).items():
            d = r[key]
            ax.errorbar(r["cpu_s"], d["rms"] / scale, yerr=[[0], [(d["max_abs"] - d["rms"]) / scale]],
                        fmt="s" if "tol0.0001" in name and not name.startswith("n400") else "o",
                        capsize=2)
            ax.annotate(f"{name} ({r['n_seeds']})", (r["cpu_s"], d["rms"] / scale), fontsize=6,
                        xytext=(3, 2), textcoords="offset points")
        ax.axhline(budget, color="r", ls="--", lw=0.8, label=blab)
        ax.set(xscale="log", yscale="log", xlabel="CPU s of one 5-pressure series (≈ free-core wall time)",
               ylabel=f"|error| of {lab}: RMS (marker), max (bar)")
        ax.set_title(f"one series vs the mean of {ref.get('name', '?')} (seeds {ref.get('seeds')})",
                     fontsize=8)
        ax.legend(fontsize=7)
        ax = axes[1, col]
        for name, r in pa["solver"].items():
            d = r[key]
            if "max_abs_error" not in d or name.startswith("ref"):
                continue
            m = float(np.sqrt(np.mean(np.square(d["paired_errors"]))))
            ax.errorbar(r["cpu_s"], m / scale, yerr=[[0], [(d["max_abs_error"] - m) / scale]],
                        fmt="o", capsize=2)
            ax.annotate(f"{name} ({r['n_seeds']})", (r["cpu_s"], m / scale), fontsize=6,
                        xytext=(3, 2), textcoords="offset points")
        ax.axhline(budget, color="r", ls="--", lw=0.8, label=blab)
        ax.set(xscale="log", yscale="log", xlabel="CPU s of one 5-pressure series",
               ylabel=f"|paired error| of {lab}")
        ax.set_title("n = 400, same samples, vs I = 2e-3 & tolerance 1e-4", fontsize=8)
        ax.legend(fontsize=7)
    _save(fig, "protocol_speed_error.png")


# ---- the cemented peak alone (reproduction_study.py peak_ladder / peak_size / peak_rate)
PEAK_REFERENCE = (1e-6, 50000)  # (tolerance, max_sweeps) of the n = 1600 reference rung
PEAK_KEYS = (("phi_peak_deg", 1.0, "φ*_P (°)"), ("cohesion_peak_pa", 1e3, "c (kN/m)"))
PHI_BUDGET_DEG, C_BUDGET = 1.0, 0.10  # item 6's budget: 1° on φ*_P, 10 % on c


def _error_stats(errors) -> dict:
    e = np.asarray(errors, float)
    return {"bias": float(e.mean()), "rms": float(np.sqrt(np.mean(e**2))),
            "max": float(np.max(np.abs(e))), "values": e.tolist()}


def _settings_key(e: dict) -> tuple:
    return (e["n"], e["tolerance"], e["max_sweeps"], e.get("inertial_target", 4e-3))


def _protocol_row(label: str, factor: str, es: list[dict], against: str, ref: dict | None,
                  ref_mean: dict, budget: dict, full: bool = False) -> dict:
    """Cost and error of one protocol. ``ref``: per-seed reference entries (paired errors, the
    protocol's error on each sample: within budget if the largest is); None: unpaired errors
    against ``ref_mean`` (other samples: within budget if the RMS is, sample scatter
    included)."""
    es = sorted(es, key=lambda e: e["seed"])
    if ref is not None:
        es = [e for e in es if e["seed"] in ref]
    row = {"protocol": label, "factor": factor, "against": against,
           "seeds": [e["seed"] for e in es], "paired": ref is not None, "full_test": full,
           "n": es[0]["n"], "tolerance": es[0]["tolerance"], "max_sweeps": es[0]["max_sweeps"],
           "inertial_target": es[0].get("inertial_target"),
           "cpu_s": _ci([_cpu(e) for e in es]),
           "wall_s": _ci([e["series_wall_time_s"] for e in es]),
           "sample_cpu_s": _ci([e.get("sample_cpu_time_s", float("nan")) for e in es]),
           "sweeps_mean": float(np.mean([t["sweeps_mean"] for e in es for t in e["tests"]])),
           "at_cap_fraction": float(np.mean([t["sweeps_at_cap"] / t["n_steps"]
                                             for e in es for t in e["tests"]]))}
    within = True
    for k, _, _ in PEAK_KEYS:
        err = [e[k] - (ref[e["seed"]][k] if ref is not None else ref_mean[k]) for e in es]
        row[k] = {"values": [e[k] for e in es], "error": _error_stats(err)}
        worst = row[k]["error"]["max"] if ref is not None else row[k]["error"]["rms"]
        within &= worst <= budget[k]
    row["within_budget"] = bool(within)
    return row


def peak_protocol_analysis(plt=None) -> dict:
    """Speed against error of the peak-only protocols (tests to ε1 = 0.005: the cemented
    peak), one factor at a time, with the budget of item 6 (1° on φ*_P, 10 % of the
    reference's c):

    - solver: each rung of ``peak_ladder`` at n = 1600, paired seed by seed with the 1e-6 rung
      (the same samples: the error the tolerance makes on each sample);
    - sample size: ``peak_size`` (n = 400, 800, 3200; other samples) against the mean over the
      seeds of the n = 1600 rung with the same solver settings, so unpaired, sample scatter
      included;
    - loading rate: ``peak_rate`` (I = 2e-3, 8e-3) paired with the I = 4e-3 rung of the same
      settings on the same samples;
    - the peak's definition: the full tests of ``table51_tight`` / ``table51_converged`` (the
      whole curve searched) paired with the peak-only rung of the same settings, and with the
      reference."""
    ladder, _ = _load("peak_ladder")
    size, _ = _load("peak_size")
    rate, _ = _load("peak_rate")
    runs = list(ladder.values())
    out: dict = {"ladder": tolerance_ladder_analysis("peak_ladder", extrapolate=False, n=1600)}

    def by_settings(entries, key):
        return {e["seed"]: e for e in entries if _settings_key(e) == key}

    ref_key = (1600, *PEAK_REFERENCE, 4e-3)
    ref = by_settings(runs, ref_key)
    if not ref:
        return out
    ref_mean = {k: float(np.mean([e[k] for e in ref.values()])) for k, _, _ in PEAK_KEYS}
    out["reference"] = {"tolerance": PEAK_REFERENCE[0], "max_sweeps": PEAK_REFERENCE[1],
                        "seeds": sorted(ref), **{k: _ci([ref[s][k] for s in sorted(ref)])
                                                 for k, _, _ in PEAK_KEYS},
                        "cpu_s": _ci([_cpu(ref[s]) for s in sorted(ref)])}
    budget = {"phi_peak_deg": PHI_BUDGET_DEG,
              "cohesion_peak_pa": C_BUDGET * ref_mean["cohesion_peak_pa"]}
    out["budget"] = budget
    rows = []
    rungs = sorted({(e["tolerance"], e["max_sweeps"]) for e in runs if e["n"] == 1600},
                   key=lambda rung: (-rung[0], rung[1]))
    for tol, cap in rungs:
        es = list(by_settings(runs, (1600, tol, cap, 4e-3)).values())
        rows.append(_protocol_row(f"n1600 tol{tol:g} sweeps{cap}", "solver", es,
                                  f"n1600 tol{PEAK_REFERENCE[0]:g} (paired)", ref, ref_mean,
                                  budget))
        # every seed of the rung, for the size rows' reference
        if (tol, cap) != PEAK_REFERENCE:
            rows[-1]["all_seeds"] = {k: _ci([e[k] for e in sorted(es, key=lambda e: e["seed"])])
                                     for k, _, _ in PEAK_KEYS}
    for key in sorted({_settings_key(e) for e in size.values()}):
        n, tol, cap, _ = key
        base = list(by_settings(runs, (1600, tol, cap, 4e-3)).values())
        if not base:
            continue
        base_mean = {k: float(np.mean([e[k] for e in base])) for k, _, _ in PEAK_KEYS}
        rows.append(_protocol_row(f"n{n} tol{tol:g} sweeps{cap}", "size",
                                  list(by_settings(size.values(), key).values()),
                                  f"n1600 tol{tol:g} sweeps{cap}, mean of {len(base)} seeds",
                                  None, base_mean, budget))
    for key in sorted({_settings_key(e) for e in rate.values()}):
        n, tol, cap, i_target = key
        base = by_settings(runs, (n, tol, cap, 4e-3))
        if base:
            rows.append(_protocol_row(f"n{n} I{i_target:g} tol{tol:g} sweeps{cap}", "rate",
                                      list(by_settings(rate.values(), key).values()),
                                      f"I 0.004, n{n} tol{tol:g} sweeps{cap} (paired)", base,
                                      ref_mean, budget))
    for group in ("table51_tight", "table51_converged"):
        full = list(_load(group)[0].values())
        if not full:
            continue
        n, tol, cap, _ = _settings_key(full[0])
        label = f"full test n{n} tol{tol:g} sweeps{cap}"
        base = by_settings(runs, (n, tol, cap, 4e-3))
        if base:
            rows.append(_protocol_row(label, "definition", full, f"peak-only n{n} tol{tol:g} "
                                      f"sweeps{cap} (paired)", base, ref_mean, budget, True))
        rows.append(_protocol_row(label, "definition and solver", full,
                                  f"n1600 tol{PEAK_REFERENCE[0]:g} (paired)", ref, ref_mean,
                                  budget, True))
    out["protocols"] = rows
    # A*(σ_a) at the chosen protocol (tolerance 1e-5 met): β through the origin over the
    # per-seed A* of peak_beta (σ_a = 50, 200 kN/m) and of the ladder's σ_a = 100 kN/m rung
    pb, _ = _load("peak_beta")
    if pb:
        first = next(iter(pb.values()))
        tol, cap = first["tolerance"], first["max_sweeps"]
        series = list(pb.values()) + list(by_settings(runs, (1600, tol, cap, 4e-3)).values())
        sa, a_star = np.array([(e["sigma_a_pa"], e["adhesion_pa"]) for e in series]).T
        beta = float(np.sum(sa * a_star) / np.sum(sa**2))
        resid = a_star - beta * sa
        se = float(np.sqrt(np.sum(resid**2) / (len(sa) - 1) / np.sum(sa**2)))
        by_sa = {f"{v:g}": _ci(a_star[sa == v]) for v in sorted(set(sa))}
        lin = stats.linregress(sa, a_star)
        out["beta"] = {"tolerance": tol, "max_sweeps": cap, "beta": beta, "beta_se": se,
                       "beta_ci95": float(stats.t.ppf(0.975, len(sa) - 1) * se),
                       "n_series": len(sa), "by_sigma_a": by_sa,
                       "free_fit": {"slope": float(lin.slope), "intercept_pa": float(lin.intercept),
                                    "r_squared": float(lin.rvalue**2)},
                       "phi_peak_by_sigma_a": {
                           f"{v:g}": _ci([e["phi_peak_deg"] for e in series
                                          if e["sigma_a_pa"] == v]) for v in sorted(set(sa))}}
    solver_ok = [r for r in rows if r["factor"] == "solver" and r["within_budget"]
                 and (r["tolerance"], r["max_sweeps"]) != PEAK_REFERENCE]
    out["cheapest_solver_within_budget"] = (min(solver_ok, key=lambda r: r["cpu_s"]["mean"])
                                            ["protocol"] if solver_ok else None)
    if plt is not None and rows:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
        for ax, (k, scale, lab) in zip(axes, PEAK_KEYS):
            for i, r in enumerate(rows):
                x = r["cpu_s"]["mean"]
                e = np.abs(np.asarray(r[k]["error"]["values"])) / scale
                marker = {"solver": "o", "size": "^", "rate": "v", "definition": "s",
                          "definition and solver": "D"}[r["factor"]]
                ax.plot([x] * len(e), e, marker, color=f"C{i % 10}", ms=4, alpha=0.45)
                ax.plot(x, r[k]["error"]["rms"] / scale, marker, color=f"C{i % 10}", ms=8,
                        label=f"{r['protocol']} vs {r['against']}")
            ax.axhline(budget[k] / scale, color="k", ls="--", lw=0.8, label="budget")
            ax.set(xscale="log", xlabel="CPU s per 5-pressure series", ylabel=f"|error| of {lab}")
        axes[1].legend(fontsize=5.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.suptitle("the cemented peak (tests to ε1 = 0.005), one factor at a time; large "
                     "marker: RMS over seeds, small: each seed", fontsize=9)
        _save(fig, "peak_protocol_speed_error.png")
    return out


def peak_protocol_table(pa: dict) -> None:
    """Print the peak-protocol table (docs/labtests.md) from :func:`peak_protocol_analysis`."""
    if "protocols" not in pa:
        return
    ref = pa["reference"]
    print(f"reference: n 1600, tolerance {ref['tolerance']:g}, seeds {ref['seeds']}: φ*_P "
          f"{ref['phi_peak_deg']['mean']:.2f} ± {ref['phi_peak_deg']['ci95']:.2f}°, c "
          f"{ref['cohesion_peak_pa']['mean'] / 1e3:.1f} ± "
          f"{ref['cohesion_peak_pa']['ci95'] / 1e3:.1f} kN/m, CPU {ref['cpu_s']['mean']:.0f} s")
    print("| factor | protocol (seeds) | against | CPU s / series | wall s | sweeps / step | "
          "at the cap | φ*_P per seed (°) | φ*_P error: bias / RMS / max (°) | c per seed "
          "(kN/m) | c error: bias / RMS / max (kN/m) | within 1° and 10 % |")
    print("| --- " * 12 + "|")
    for r in pa["protocols"]:
        phi, c = r["phi_peak_deg"], r["cohesion_peak_pa"]
        pe, ce = phi["error"], c["error"]
        print(f"| {r['factor']} | {r['protocol']} ({', '.join(map(str, r['seeds']))}) | "
              f"{r['against']} | {r['cpu_s']['mean']:.0f} | {r['wall_s']['mean']:.0f} | "
              f"{r['sweeps_mean']:.0f} | {100 * r['at_cap_fraction']:.0f} % | "
              f"{', '.join(f'{v:.2f}' for v in phi['values'])} | "
              f"{pe['bias']:+.2f} / {pe['rms']:.2f} / {pe['max']:.2f} | "
              f"{', '.join(f'{v / 1e3:.1f}' for v in c['values'])} | "
              f"{ce['bias'] / 1e3:+.1f} / {ce['rms'] / 1e3:.1f} / {ce['max'] / 1e3:.1f} | "
              f"{'yes' if r['within_budget'] else 'no'} |")
        if "all_seeds" in r:
            a = r["all_seeds"]
            print(f"|  | (all seeds of this rung: φ*_P {a['phi_peak_deg']['mean']:.2f} ± "
                  f"{a['phi_peak_deg']['ci95']:.2f}°, c {a['cohesion_peak_pa']['mean'] / 1e3:.1f}"
                  f" ± {a['cohesion_peak_pa']['ci95'] / 1e3:.1f} kN/m, "
                  f"{a['cohesion_peak_pa']['n']} seeds) |" + " |" * 10)
    print("cheapest solver setting within the budget:", pa["cheapest_solver_within_budget"])
    if "beta" in pa:
        b = pa["beta"]
        fit = b["free_fit"]
        print(f"β = {b['beta']:.3f} ± {b['beta_ci95']:.3f} (95 %, {b['n_series']} series); free "
              f"fit slope {fit['slope']:.3f}, intercept {fit['intercept_pa'] / 1e3:.1f} kN/m, "
              f"R² {fit['r_squared']:.3f}")
        for k, v in b["by_sigma_a"].items():
            ph = b["phi_peak_by_sigma_a"][k]
            print(f"  σ_a {float(k) / 1e3:g} kN/m: A* {v['mean'] / 1e3:.1f} (values "
                  f"{[round(x / 1e3, 1) for x in v['values']]}), φ*_P {ph['mean']:.2f}°")


if __name__ == "__main__":
    main()
