"""Reproduction study of the lab tests (docs/labtests.md, "Reproduction study").

Runs named groups of biaxial series and simple shear tests, one process, one test at a time,
and appends each result to ``calibration/results/<group>.json`` (a rerun skips what is done):

    python calibration/reproduction_study.py table51 shear sigma_a mu_s protocol
    python calibration/reproduction_study.py --figures      # plots from the JSON files only

Groups:
  table51   μ_s 0.3, μ_r 0.1, σ_a 100 kN/m, 3 seeds × (p = 0.1–1.6 MN/m and p = 1–16 MN/m)
  sigma_a   σ_a ∈ {0, 50, 200, 400} kN/m (100 from table51) at p = 0.1–1.6 MN/m, 3 seeds
  mu_s      φ*_R against μ_s for μ_r ∈ {0, 0.1}, σ_a = 0, p = 1, 2, 4 MN/m, seeds 1–3
  shear     periodic simple shear, σ = 1 MN/m: (μ_s, μ_r) = (0, 0) and (0.3, 0)
  protocol  speed against error = protocol_solver (I ∈ {2e-3, 4e-3, 8e-3}, tolerance ∈ {1e-4,
            1e-3, 1e-2}, paired on the same samples against I = 2e-3 & tolerance 1e-4) then
            protocol_size (n ∈ {200, 800, 1600} against n = 1600), then protocol_combined
            (n = 800 and 1600 at tolerance 1e-4); each can run as its own process (separate
            JSON files)
  (the groups above ran the column membrane; those below the envelope membrane)
  membrane  envelope membrane at n = 400 and 800, seeds 1–5 (compare the column's protocol_*)
  mu_s0     μ_s = 0 (and 0.3) at μ_r ∈ {0, 0.1}, σ_a = 0, seeds 1–3, envelope membrane
  sweeps    n = 800, tolerance 1e-4 at max_sweeps 200 / 1000 (sweeps_tight: 1e-5 at 1000)
  table51_tight  table 5.1 at the reproduction protocol (n = 1600, tolerance 1e-4), seeds 1–6
  table51_converged  table 5.1 at n = 1600, tolerance 1e-5 (max_sweeps 1000), seeds 1–4
  beta      σ_a = 200 and 50 kN/m at the reproduction protocol, seeds 1–4
  tolerance_limit  table 5.1 at n = 400, tolerance 1e-4 / 1e-5 / 1e-6 (max_sweeps 1000 / 5000
            / 5000), seeds 1–3: does c converge as the tolerance goes to zero?
  peak_ladder  the cemented peak alone (tests end at ε1 = 0.005) at n = 1600, seeds 1–4,
            tolerance 1e-4 / 1e-5 / 1e-5 / 1e-6 (max_sweeps 200 / 1000 / 20000 / 50000)
  peak_ladder_loose  the ladder without the 1e-6 rung, seeds 3–4
  peak_ladder_between  tolerance 3e-5 (max_sweeps 5000) and 1e-5 (max_sweeps 400), seeds 1–2
  peak_size  the same at n = 400, 800 (seeds 1–4) and 3200 (seeds 1–2), tolerance 1e-5
            (max_sweeps 20000)
  peak_rate  the same at n = 1600 with inertial number 2e-3 and 8e-3, seeds 1–2
  peak_beta  the same at n = 1600, tolerance 1e-5 met, σ_a = 200 and 50 kN/m, seeds 1–2

  --seeds 1,3  only these seeds (groups with seeds); processes may share a group
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
import time
import warnings
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from slidesim.labtests.biaxial import BiaxialSettings, run_series
from slidesim.labtests.mohr_coulomb import _finite
from slidesim.labtests.sample import make_sample

RESULTS = Path(__file__).parent / "results"
LOW_P = [1e5, 2e5, 4e5, 8e5, 1.6e6]  # p/σ_a = 1–16 at σ_a = 100 kN/m: resolves c
THESIS_P = [1e6, 2e6, 4e6, 8e6, 1.6e7]  # the thesis' pressures
SEEDS = (1, 2, 3)
# the groups of the first study (table51 … protocol_combined) ran the thesis' column membrane,
# the default until the envelope membrane replaced it (docs/labtests.md, "Membranes"); their
# functions keep it, so that a rerun reproduces what is stored
COLUMN = BiaxialSettings(membrane="column")
# the table-5.1 reproduction protocol (docs/labtests.md, "Table 5.1"): n = 1600, solver
# tolerance 1e-4, envelope membrane; max_sweeps from the `sweeps` group
TIGHT_N = 1600

_samples: dict = {}


def sample(n: int, seed: int, periodic: bool = False):
    key = (n, seed, periodic)
    if key not in _samples:
        kw = {"aspect": 1.0, "d_min": 0.6, "d_max": 2.4, "periodic": True} if periodic else {}
        _samples[key] = make_sample(n, seed=seed, **kw)
    return _samples[key]


def _load(group: str) -> dict:
    path = RESULTS / f"{group}.json"
    return json.loads(path.read_text()) if path.exists() else {}


def _save(group: str, data: dict) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{group}.json"
    tmp = path.with_suffix(f".json.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(_finite(data), indent=1, allow_nan=False))
    os.replace(tmp, path)  # atomic: a reader never sees half a file


@contextmanager
def _locked(group: str):
    """Hold ``<group>.json.lock`` while reading, updating and writing the group's file, so
    that several processes (``--seeds``) can add their series to the same group."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / f"{group}.json.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _store(group: str, name: str, entry: dict) -> None:
    with _locked(group):
        data = _load(group)
        data[name] = entry
        _save(group, data)


def biaxial_job(group: str, name: str, n: int, seed: int, pressures, mu_s, mu_r, sigma_a,
                settings: BiaxialSettings | None = None) -> dict:
    """Run one series (unless already stored) and store its summary under ``name``."""
    data = _load(group)
    if name in data:
        return data[name]
    settings = settings or COLUMN
    start, cpu_start = time.perf_counter(), time.process_time()
    s = sample(n, seed)
    t_sample, cpu_sample = time.perf_counter() - start, time.process_time() - cpu_start
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            series = run_series(s, pressures, mu_s, mu_r, sigma_a, settings)
    except Exception as exc:  # noqa: BLE001 — recorded, not hidden: the docs report failed series
        entry = {"failed": f"{type(exc).__name__}: {exc}", "n": n, "seed": seed,
                 "mu_s": mu_s, "mu_r": mu_r, "sigma_a_pa": sigma_a}
        _store(group, name, entry)
        print(f"[{group}] {name}: FAILED {exc}", flush=True)
        return entry
    summary = series.summary()
    summary.update({"n": n, "seed": seed, "pressures_pa": list(pressures), "mu_s": mu_s,
                    "mu_r": mu_r, "sigma_a_pa": sigma_a, "tolerance": settings.tolerance,
                    "max_sweeps": settings.max_sweeps, "membrane": settings.membrane,
                    "inertial_target": settings.inertial_target, "dt_s": settings.dt,
                    "series_wall_time_s": time.perf_counter() - start - t_sample,
                    # CPU time of this process: the wall time on a free core (the machine is
                    # shared, and the study runs under nice, so the wall time depends on the load)
                    "series_cpu_time_s": time.process_time() - cpu_start - cpu_sample,
                    "sample_cpu_time_s": cpu_sample,
                    "curves": [{"eps_q": r.eps_q[::2].round(5).tolist(),
                                "q_over_p": (r.q[::2] / r.pressure).round(4).tolist(),
                                "eps_p": r.eps_p[::2].round(5).tolist()} for r in series.tests]})
    entry = json.loads(json.dumps(summary, default=float))
    _store(group, name, entry)
    print(f"[{group}] {name}: φ*_P = {summary['phi_peak_deg']:.1f}°, c = "
          f"{summary['cohesion_peak_pa'] / 1e3:.0f} kN/m, φ*_R = {summary['phi_res_deg']:.1f}°, "
          f"{summary['series_wall_time_s']:.0f} s", flush=True)
    return entry


def table51():
    for seed in SEEDS:
        biaxial_job("table51", f"low_p_seed{seed}", 400, seed, LOW_P, 0.3, 0.1, 1e5)
    for seed in SEEDS:
        biaxial_job("table51", f"thesis_p_seed{seed}", 400, seed, THESIS_P, 0.3, 0.1, 1e5)


def sigma_a():
    for sa in (0.0, 5e4, 2e5, 4e5):
        for seed in SEEDS:
            biaxial_job("sigma_a", f"sa{sa:g}_seed{seed}", 400, seed, LOW_P, 0.3, 0.1, sa)


def mu_s():
    for mu_r in (0.0, 0.1):
        for ms in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.8):
            biaxial_job("mu_s", f"mur{mu_r:g}_mus{ms:g}", 400, 1, [1e6, 2e6, 4e6], ms, mu_r, 0.0)
    # a series that diverged even after run_series' retry at Δt/2 (a membrane disk ejected at
    # μ_s ≲ 0.05, σ_a = 0: docs/labtests.md) is rerun once at Δt/4; both entries stay stored
    base = COLUMN
    for name, e in list(_load("mu_s").items()):
        if "failed" in e and "_dt" not in name:
            biaxial_job("mu_s", f"{name}_dt{base.dt / 4:g}", 400, 1, [1e6, 2e6, 4e6], e["mu_s"],
                        e["mu_r"], 0.0, replace(base, dt=base.dt / 4))
    # seeds 2 and 3 (one seed's φ*_R scatters by several degrees); μ_s = 0 is left out, it
    # diverged at every Δt tried on seed 1
    for seed in (2, 3):
        for mu_r in (0.0, 0.1):
            for ms in (0.05, 0.1, 0.2, 0.3, 0.5, 0.8):
                biaxial_job("mu_s", f"mur{mu_r:g}_mus{ms:g}_seed{seed}", 400, seed,
                            [1e6, 2e6, 4e6], ms, mu_r, 0.0)
        _samples.clear()


def shear():
    from slidesim.labtests.shear import run_shear, summary

    for ms, mr in ((0.0, 0.0), (0.3, 0.0)):
        name = f"mus{ms:g}_mur{mr:g}"
        data = _load("shear")
        if name in data:
            continue
        start = time.perf_counter()
        s = sample(400, 2, periodic=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            r = run_shear(s, 1e6, ms, mr)
        out = summary(r)
        out.update({"mu_s": ms, "mu_r": mr, "n": 400, "seed": 2,
                    "total_wall_time_s": time.perf_counter() - start,
                    "gamma": r.gamma.round(4).tolist(), "mu": r.mu.round(4).tolist(),
                    "sample_solid_fraction": s.solid_fraction,
                    "sample_coordination": s.coordination})
        data = _load("shear")
        data[name] = json.loads(json.dumps(out, default=float))
        _save("shear", data)
        print(f"[shear] {name}: μ*_c = {r.mu_c:.3f} ± {r.mu_c_std:.3f}, {r.wall_time_s:.0f} s",
              flush=True)


# Speed against error (item 6), table-5.1 parameters at LOW_P. The default protocol is
# n = 400, I = 4e-3, tolerance 1e-3 (stored in table51.json as low_p_seed*).
#   protocol_solver: loading rate and solver tolerance on the *same* samples (n = 400) against
#     the tightest affordable reference I = 2e-3 and tolerance 1e-4 together (paired per seed);
#   protocol_size: n = 200, 800, 1600 at the default settings (new samples per n: the error
#     includes the sample-to-sample scatter; reference n = 1600).
# Cheap and informative first, seeds last: whatever is done when the time runs out is usable.
SOLVER_VARIANTS = {"ref_I0.002_tol0.0001": {"inertial_target": 2e-3, "tolerance": 1e-4},
                   "default": {}, "I0.008": {"inertial_target": 8e-3},
                   "tol0.01": {"tolerance": 1e-2}, "I0.002": {"inertial_target": 2e-3},
                   "tol0.0001": {"tolerance": 1e-4}}
SOLVER_ORDER = ["I0.008", "tol0.01", "default", "I0.002", "tol0.0001", "ref_I0.002_tol0.0001"]
SIZE_JOBS = [("n200", 200, 1), ("n200", 200, 2), ("n200", 200, 3), ("n800", 800, 1),
             ("n1600", 1600, 1), ("n800", 800, 2), ("n1600", 1600, 2), ("n800", 800, 3),
             ("n1600", 1600, 3), ("n200", 200, 4), ("n200", 200, 5)]
# the tight solver tolerance at the larger sizes: is the size result a tolerance artefact, and
# the tightest affordable reference for both (n = 1600, tolerance 1e-4)
COMBINED_JOBS = [("n800_tol0.0001", 800, 1), ("n800_tol0.0001", 800, 2),
                 ("n800_tol0.0001", 800, 3), ("n1600_tol0.0001", 1600, 1),
                 ("n1600_tol0.0001", 1600, 2), ("n1600_tol0.0001", 1600, 3)]


def protocol_solver(seeds=(1, 2, 3, 4, 5)):
    base = COLUMN
    for seed in seeds:
        for name in SOLVER_ORDER:
            biaxial_job("protocol_solver", f"{name}_seed{seed}", 400, seed, LOW_P, 0.3, 0.1, 1e5,
                        replace(base, **SOLVER_VARIANTS[name]))


def protocol_size():
    for name, n, seed in SIZE_JOBS:
        biaxial_job("protocol_size", f"{name}_seed{seed}", n, seed, LOW_P, 0.3, 0.1, 1e5)
        _samples.clear()  # one sample per (n, seed): free the memory


def protocol_combined():
    settings = replace(COLUMN, tolerance=1e-4)
    for name, n, seed in COMBINED_JOBS:
        biaxial_job("protocol_combined", f"{name}_seed{seed}", n, seed, LOW_P, 0.3, 0.1, 1e5,
                    settings)
        _samples.clear()


def protocol():
    """The three protocol groups, one after the other (they can also run as separate
    processes: separate JSON files)."""
    protocol_solver()
    protocol_size()
    protocol_combined()


# ---- after the membrane fix (docs/labtests.md, "Membranes" and "Table 5.1 reproduction")
ENVELOPE = BiaxialSettings(membrane="envelope")


def membrane():
    """Envelope against column membrane on the samples of the protocol study (table-5.1
    parameters, default solver settings): n = 400 and 800, seeds 1–5; the column results are
    protocol_solver default_seed* and protocol_size n800_seed*."""
    for n in (400, 800):
        for seed in (1, 2, 3, 4, 5):
            biaxial_job("membrane", f"envelope_n{n}_seed{seed}", n, seed, LOW_P, 0.3, 0.1, 1e5,
                        ENVELOPE)
        _samples.clear()


def mu_s0():
    """μ_s = 0 (φ*₀ of eq. 3.10), which every column-membrane series failed: envelope
    membrane, μ_r ∈ {0, 0.1}, σ_a = 0, p = 1, 2, 4 MN/m, seeds 1–3 (mu_s_envelope.json);
    and μ_s = 0.3, μ_r = 0 / 0.1 on the same seeds, to compare with the column's mu_s.json."""
    for seed in SEEDS:
        for mu_r in (0.0, 0.1):
            for ms in (0.0, 0.3):
                tag = "" if seed == 1 else f"_seed{seed}"
                biaxial_job("mu_s_envelope", f"mur{mu_r:g}_mus{ms:g}{tag}", 400, seed,
                            [1e6, 2e6, 4e6], ms, mu_r, 0.0, ENVELOPE)
        _samples.clear()


SWEEP_CAPS = (200, 1000)


def sweeps(variants=((1e-4, 200), (1e-4, 1000))):
    """Is the 200-sweep cap the error at tolerance 1e-4? One n = 800 series (seed 1, envelope
    membrane) at tolerance 1e-4 with max_sweeps 200 and 1000 (``sweeps_tight``: tolerance
    1e-5 with 1000, a tighter reference, if affordable)."""
    for tol, cap in variants:
        biaxial_job("sweeps", f"n800_tol{tol:g}_sweeps{cap}_seed1", 800, 1, LOW_P, 0.3, 0.1,
                    1e5, replace(ENVELOPE, tolerance=tol, max_sweeps=cap))


def sweeps_tight():
    sweeps(((1e-5, 1000),))


def tight_settings():
    """The reproduction protocol: tolerance 1e-4, envelope membrane, max_sweeps 200 (the
    `sweeps` group: raising the cap changes the result by less than the seed scatter, at
    several times the cost; docs/labtests.md)."""
    return replace(ENVELOPE, tolerance=1e-4, max_sweeps=200)


def table51_tight(seeds=(1, 2, 3, 4, 5, 6)):
    """Table 5.1 at the reproduction protocol, n = 1600, as many seeds as the time allows
    (each series is stored when done: whatever finished is usable)."""
    for seed in seeds:
        biaxial_job("table51_tight", f"n{TIGHT_N}_seed{seed}", TIGHT_N, seed, LOW_P, 0.3, 0.1,
                    1e5, tight_settings())
        _samples.clear()


def table51_converged(seeds=(1, 2, 3, 4)):
    """Table 5.1 at n = 1600 with the solver tolerance a decade tighter than the reproduction
    protocol (1e-5, max_sweeps 1000): how far c of the reproduction protocol is from its
    solver-converged value, on the same samples as ``table51_tight``."""
    for seed in seeds:
        biaxial_job("table51_converged", f"n{TIGHT_N}_tol1e-05_seed{seed}", TIGHT_N, seed, LOW_P,
                    0.3, 0.1, 1e5, replace(ENVELOPE, tolerance=1e-5, max_sweeps=1000))
        _samples.clear()


TOLERANCE_LADDER = ((1e-4, 1000), (1e-5, 5000), (1e-6, 5000))


def tolerance_limit(seeds=(1, 2, 3), ladder=TOLERANCE_LADDER):
    """Does c converge as the Gauss–Seidel tolerance goes to zero? Table 5.1 on n = 400
    samples (envelope membrane, p = 0.1–1.6 MN/m) down a ladder of tolerances with caps high
    enough that the tolerance, not the cap, ends most steps; paired on the same samples."""
    for seed in seeds:
        for tol, cap in ladder:
            biaxial_job("tolerance_limit", f"n400_tol{tol:g}_sweeps{cap}_seed{seed}", 400, seed,
                        LOW_P, 0.3, 0.1, 1e5, replace(ENVELOPE, tolerance=tol, max_sweeps=cap))


def beta(seeds=(1, 2, 3, 4), sigmas=(2e5, 5e4)):
    """A*(σ_a) at the reproduction protocol (σ_a = 100 kN/m is table51_tight): σ_a = 200 and
    50 kN/m at the same pressures p = 0.1–1.6 MN/m, seed by seed (both σ_a on one sample
    before the next)."""
    for seed in seeds:
        for sa in sigmas:
            biaxial_job("beta", f"sa{sa:g}_seed{seed}", TIGHT_N, seed, LOW_P, 0.3, 0.1, sa,
                        tight_settings())
        _samples.clear()


# ---- the cemented peak alone (docs/labtests.md, "The cemented peak: a ladder at n = 1600")
# Every test ends at ε1 = 0.005, past the cemented peak (ε1 ≈ 0.0005–0.0015), at 13 % of the
# steps of a full test. Runs are deterministic, so up to there a test is step for step the
# full test: its q_peak is the largest q of the first 0.5 % of strain, the cemented peak
# (φ*_R and ψ of these series mean nothing).
PEAK_STRAIN = 0.005
PEAK_ONLY = replace(ENVELOPE, strain_max=PEAK_STRAIN)
# (tolerance, max_sweeps): the reproduction protocol's and table51_converged's settings, then
# caps that the tolerance, not the cap, ends most steps
PEAK_LADDER = ((1e-4, 200), (1e-5, 1000), (1e-5, 20000), (1e-6, 50000))


def peak_ladder(seeds=(1, 2, 3, 4), ladder=PEAK_LADDER):
    """Does the cemented peak converge with the tolerance at n = 1600? Table 5.1 to
    ε1 = 0.005 on the samples of table51_tight/table51_converged, down the ladder."""
    for seed in seeds:
        for tol, cap in ladder:
            biaxial_job("peak_ladder", f"n{TIGHT_N}_tol{tol:g}_sweeps{cap}_seed{seed}", TIGHT_N,
                        seed, LOW_P, 0.3, 0.1, 1e5,
                        replace(PEAK_ONLY, tolerance=tol, max_sweeps=cap))
        _samples.clear()


def peak_ladder_loose(seeds=(3, 4)):
    """The ladder without its 1e-6 rung (≈ 50 min of CPU per series at n = 1600): more seeds
    for the rungs that the 1e-6 rung of seeds 1–2 measures."""
    peak_ladder(seeds, PEAK_LADDER[:-1])


# between the reproduction protocol's rung and 1e-5 (max_sweeps 1000): a looser tolerance that
# is met, and 1e-5 with a lower cap
PEAK_LADDER_BETWEEN = ((3e-5, 5000), (1e-5, 400))


def peak_ladder_between(seeds=(1, 2)):
    """Rungs between 1e-4 and 1e-5 on the samples that have the 1e-6 reference: where does
    the error on c cross 10 %?"""
    peak_ladder(seeds, PEAK_LADDER_BETWEEN)


def peak_size(seeds=(1, 2, 3, 4), sizes=(400, 800, 3200), tolerance=1e-5, max_sweeps=20000):
    """The cemented peak against the sample size at a tolerance the ladder shows converged:
    n = 400, 800 and 3200 (n = 1600 is peak_ladder's), ε1 ≤ 0.005."""
    for n in sizes:
        for seed in seeds if n < 3200 else [s for s in seeds if s <= 2]:
            biaxial_job("peak_size", f"n{n}_tol{tolerance:g}_sweeps{max_sweeps}_seed{seed}", n,
                        seed, LOW_P, 0.3, 0.1, 1e5,
                        replace(PEAK_ONLY, tolerance=tolerance, max_sweeps=max_sweeps))
            _samples.clear()


def peak_rate(seeds=(1, 2), rates=(2e-3, 8e-3), tolerance=1e-5, max_sweeps=20000):
    """The cemented peak against the loading rate: inertial number 2e-3 and 8e-3 (4e-3 is
    peak_ladder's) at n = 1600, ε1 ≤ 0.005, on the peak_ladder samples."""
    for seed in seeds:
        for rate in rates:
            biaxial_job("peak_rate", f"n{TIGHT_N}_I{rate:g}_tol{tolerance:g}_sweeps{max_sweeps}"
                        f"_seed{seed}", TIGHT_N, seed, LOW_P, 0.3, 0.1, 1e5,
                        replace(PEAK_ONLY, tolerance=tolerance, max_sweeps=max_sweeps,
                                inertial_target=rate))
        _samples.clear()


def peak_beta(seeds=(1, 2), sigmas=(2e5, 5e4), tolerance=1e-5, max_sweeps=20000):
    """A*(σ_a) and β at the peak-only protocol (σ_a = 100 kN/m is peak_ladder's): σ_a = 200
    and 50 kN/m at p = 0.1–1.6 MN/m, n = 1600, tolerance 1e-5 met."""
    for seed in seeds:
        for sa in sigmas:
            biaxial_job("peak_beta", f"sa{sa:g}_tol{tolerance:g}_sweeps{max_sweeps}_seed{seed}",
                        TIGHT_N, seed, LOW_P, 0.3, 0.1, sa,
                        replace(PEAK_ONLY, tolerance=tolerance, max_sweeps=max_sweeps))
        _samples.clear()


GROUPS = {"table51": table51, "sigma_a": sigma_a, "mu_s": mu_s, "shear": shear,
          "protocol": protocol, "protocol_solver": protocol_solver,
          "protocol_size": protocol_size, "protocol_combined": protocol_combined,
          "membrane": membrane, "mu_s0": mu_s0, "sweeps": sweeps, "sweeps_tight": sweeps_tight,
          "table51_tight": table51_tight, "table51_converged": table51_converged,
          "beta": beta, "tolerance_limit": tolerance_limit, "peak_ladder": peak_ladder,
          "peak_ladder_loose": peak_ladder_loose, "peak_ladder_between": peak_ladder_between,
          "peak_size": peak_size,
          "peak_rate": peak_rate, "peak_beta": peak_beta}


if __name__ == "__main__":
    args = sys.argv[1:] or list(GROUPS)
    # --seeds 1,3: run only these seeds of the groups that take seeds (several processes can
    # share a group: each series is stored under a file lock)
    seeds = None
    if "--seeds" in args:
        i = args.index("--seeds")
        seeds = tuple(int(v) for v in args[i + 1].split(","))
        del args[i:i + 2]
    for group in args:
        if group == "--figures":
            sys.path.insert(0, str(Path(__file__).parent.parent))
            from calibration.figures import main as figures

            figures()
        elif seeds is not None:
            GROUPS[group](seeds=seeds)
        else:
            GROUPS[group]()
