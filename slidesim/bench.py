"""Benchmarks of the NSCD engine on dense settled piles (speed, and speed against accuracy).

Scene: :func:`slidesim.packing.settled_pile` — a dense polydisperse packing (d 0.8–1.2 m,
ρ = 2600 kg/m³) in a box of three lines, gravity, μ_s = 0.5 between disks, frictionless walls
(so that the floor carries the whole weight of a static pile), Δt = 1 ms, θ = 0.5. The pile
first settles for a few steps at a loose tolerance, then N steps are timed.

Figures (one :class:`SizeResult` per size):

- the cost of one step, ms, split by phase: ``detect`` (:func:`slidesim.step.detect_contacts`),
  ``solve`` (:func:`slidesim.step.solve_contacts`: local problems, warm start, sweeps) and
  ``other`` (Δt, drive lines, free velocity, energy ledger, integration, bonds, record);
- Gauss–Seidel throughput, contact updates per second = Δ ``sim.contact_updates`` (Σ sweeps ×
  active contacts) / solve time;
- sweeps per step and the non-converged steps.

Accuracy (:func:`accuracy`): the same settled scene is stepped from the same state at each
tolerance and at a tight reference (1e-6); reported are the relative error of the floor's
normal resultant (averaged over the steps) against the pile's weight and against the
reference, the relative error of
the contact forces against the reference (‖f − f_ref‖ / ‖f_ref‖ over the contacts present in
both), and the time per step.

Timings use ``time.perf_counter``; numba kernels are compiled (and cached) before any timing.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace

import numpy as np

from slidesim import step as phases
from slidesim.packing import settled_pile
from slidesim.bench_defaults import SIZES, SOLVERS
from slidesim.engine import nlgs
from slidesim.loads.base import GRAVITY_M_S2
from slidesim.simulation import SolverSettings

DT = 1e-3
"""s, the time step of the benchmark scenes."""
D_MIN, D_MAX = 0.8, 1.2
"""m, the diameter range of the piles."""
MU_S = 0.5


@dataclass
class SizeResult:
    """Timing of one pile size (all times per step, ms)."""

    n_disks: int
    steps: int
    tolerance: float
    method: str
    n_contacts: float  # mean candidate pairs
    n_active: float  # mean contacts with N > 0
    step_ms: float
    detect_ms: float
    solve_ms: float
    other_ms: float
    sweeps_per_step: float
    updates_per_s: float  # Gauss–Seidel contact updates per second of solve time
    nonconverged_steps: int
    max_overlap_rel: float  # largest overlap / smallest radius over the timed steps
    setup_s: float  # s, building and settling the pile


@dataclass
class AccuracyResult:
    """One tolerance of the accuracy sweep."""

    tolerance: float
    step_ms: float
    sweeps_per_step: float
    floor_error_weight: float  # |N_floor − W| / W
    floor_error_reference: float  # |N_floor − N_floor,ref| / N_floor,ref
    force_error_reference: float  # ‖f − f_ref‖ / ‖f_ref‖
    nonconverged_steps: int


def bench_pile(n: int, *, seed: int = 0, settle_steps: int = 50, settle_tolerance: float = 1e-2,
               max_sweeps: int = 5000):
    """The benchmark scene: a settled pile of ``n`` disks (see the module doc)."""
    sim = settled_pile(n, D_MIN, D_MAX, seed=seed, mu_s=MU_S, wall_mu_s=0.0, dt=DT,
                       solver=SolverSettings(tolerance=settle_tolerance, max_sweeps=max_sweeps))
    sim.run(steps=settle_steps)
    return sim


TIMED_AS = {"detect_contacts": "detect", "solve_contacts": "solve"}
"""Phase of :func:`slidesim.step.step` → its timer; every other phase is "other"."""


def timed_step(sim, timers: dict[str, float]):
    """One step of :func:`slidesim.step.step` (the phase list itself, timed), adding seconds to
    ``timers`` ("detect", "solve", "other"); counts non-converged steps like
    :meth:`Simulation.step`."""
    by_phase: dict[str, float] = {}
    stats = phases.step(sim, by_phase)
    for phase, seconds in by_phase.items():
        key = TIMED_AS.get(phase, "other")
        timers[key] = timers.get(key, 0.0) + seconds
    if not stats.converged:
        sim.nonconverged_steps += 1
    return stats


def _timed_run(sim, steps: int):
    timers: dict[str, float] = {}
    updates0 = sim.contact_updates
    nonconverged0 = sim.nonconverged_steps
    rows = [timed_step(sim, timers) for _ in range(steps)]
    total = sum(timers.values())
    return rows, timers, total, sim.contact_updates - updates0, sim.nonconverged_steps - nonconverged0


def warm_up(variants=("gauss_seidel",)) -> None:
    """Compile (or load from the cache) every kernel of the solver ``variants`` (of
    :data:`SOLVERS`) on a tiny pile, so timings exclude it."""
    sim = bench_pile(50, settle_steps=3)
    start = sim.state_dict()
    for variant in variants:
        sim.load_state_dict(start)
        sim.solver = solver_settings(variant, 1e-3, 100)
        _timed_run(sim, 2)


def bench_size(n: int, steps: int = 20, tolerance: float = 1e-3, settle_steps: int = 50,
               seed: int = 0, method: str = "gauss_seidel") -> SizeResult:
    """Time ``steps`` steps of a settled pile of ``n`` disks at ``tolerance`` with the
    contact solver ``method``, a variant of :data:`SOLVERS` (mprgp: tolerance in m/s, the
    velocity measure)."""
    t0 = time.perf_counter()
    sim = bench_pile(n, seed=seed, settle_steps=settle_steps)
    setup = time.perf_counter() - t0
    name, _, acceleration = method.partition("+")
    measure = "max_velocity_change" if name == "mprgp" else sim.solver.measure
    sim.solver = replace(sim.solver, tolerance=tolerance, method=name, measure=measure,
                         acceleration=acceleration or "none")
    rows, timers, total, updates, nonconverged = _timed_run(sim, steps)
    ms = 1e3 / steps
    return SizeResult(
        n_disks=n, steps=steps, tolerance=tolerance, method=method,
        n_contacts=float(np.mean([s.n_contacts for s in rows])),
        n_active=float(np.mean([s.n_active for s in rows])),
        step_ms=total * ms, detect_ms=timers["detect"] * ms, solve_ms=timers["solve"] * ms,
        other_ms=timers["other"] * ms,
        sweeps_per_step=float(np.mean([s.sweeps for s in rows])),
        updates_per_s=updates / timers["solve"] if timers["solve"] > 0 else 0.0,
        nonconverged_steps=nonconverged,
        max_overlap_rel=max(s.max_overlap for s in rows) / float(sim.disks.r.min()),
        setup_s=setup)


def _floor_and_forces(sim):
    c = sim.contacts
    return sim.line_resultant("floor").normal, c.key.copy(), c.forces(sim.dt)


def _force_error(key, force, key_ref, force_ref) -> float:
    common, ia, ib = np.intersect1d(key, key_ref, assume_unique=True, return_indices=True)
    if len(common) == 0:
        return float("nan")
    diff = force[ia, :2] - force_ref[ib, :2]
    ref = np.linalg.norm(force_ref[:, :2])
    return float(np.linalg.norm(diff) / ref) if ref > 0 else float("nan")


def _settled_start(n: int, seed: int, settle_steps: int, steps_at_1e3: int, cold_start: bool,
                   **pile):
    """A settled pile (``settle_steps`` at 1e-2, then ``steps_at_1e3`` at 1e-3), its state to
    restart from (warm-start impulses cleared with ``cold_start``) and its weight (N)."""
    sim = bench_pile(n, seed=seed, settle_steps=settle_steps, **pile)
    sim.solver = replace(sim.solver, tolerance=1e-3)
    sim.run(steps=steps_at_1e3)
    start = sim.state_dict()
    if cold_start:
        start["contacts.impulse"][:] = 0.0
    return sim, start, float(np.sum(sim.disks.mass)) * GRAVITY_M_S2


def _steps_from(sim, start: dict, settings: SolverSettings, steps: int):
    """Step ``sim`` ``steps`` times from the state ``start`` with ``settings``.

    Returns (StepStats rows, timed seconds, non-converged steps, the floor's normal load
    averaged over the steps (N; the pile is nearly, not exactly, static), the last step's
    contact keys and forces)."""
    sim.load_state_dict(start)
    sim.solver = settings
    timers: dict[str, float] = {}
    nonconverged0 = sim.nonconverged_steps
    rows, floors = [], []
    for _ in range(steps):
        rows.append(timed_step(sim, timers))
        floors.append(sim.line_resultant("floor").normal)
    _, key, force = _floor_and_forces(sim)
    return (rows, sum(timers.values()), sim.nonconverged_steps - nonconverged0,
            float(np.mean(floors)), key, force)


def accuracy(n: int = 1000, tolerances=(1e-2, 1e-3, 1e-4), reference: float = 1e-6,
             steps: int = 10, settle_steps: int = 1000, seed: int = 0,
             max_sweeps: int = 20000, cold_start: bool = True
             ) -> tuple[list[AccuracyResult], AccuracyResult]:
    """Speed against error: step the same settled pile from the same state at each tolerance.

    The pile settles ``settle_steps`` steps at 1e-2, then 100 steps at 1e-3 (close to static,
    so the floor load is the weight); each tolerance then runs ``steps`` steps from that
    state. With ``cold_start`` the warm-start impulses of that state are cleared, so that
    the first step has to build the force network from zero (otherwise a static pile starts
    converged and every tolerance stops after ``min_sweeps``). Returns the results per
    tolerance and the reference's own line.
    """
    sim, start, weight = _settled_start(n, seed, settle_steps, 100, cold_start,
                                        max_sweeps=max_sweeps)

    def run_at(tol):
        return _steps_from(sim, start, replace(sim.solver, tolerance=tol, max_sweeps=max_sweeps),
                           steps)

    rows, total, nonconv, floor_ref, key_ref, force_ref = run_at(reference)
    ref_line = AccuracyResult(reference, 1e3 * total / steps,
                              float(np.mean([s.sweeps for s in rows])),
                              abs(floor_ref - weight) / weight, 0.0, 0.0, nonconv)
    out = []
    for tol in tolerances:
        rows, total, nonconv, floor, key, force = run_at(tol)
        out.append(AccuracyResult(
            tol, 1e3 * total / steps, float(np.mean([s.sweeps for s in rows])),
            abs(floor - weight) / weight, abs(floor - floor_ref) / abs(floor_ref),
            _force_error(key, force, key_ref, force_ref), nonconv))
    return out, ref_line


@dataclass
class SolverPoint:
    """One (method, tolerance) of the solver comparison; errors against the reference run."""

    method: str  # a variant of SOLVERS
    tolerance: float  # m/s, the velocity measure (max_velocity_change)
    step_ms: float
    sweeps_per_step: float  # Gauss–Seidel sweeps, or MPRGP products W·p
    floor_error_reference: float  # |N_floor − N_floor,ref| / W, mean floor load over the steps
    force_error_reference: float  # ‖f − f_ref‖ / ‖f_ref‖ at the last step
    nonconverged_steps: int


def solver_settings(variant: str, tolerance: float, max_sweeps: int) -> SolverSettings:
    """SolverSettings of a variant of :data:`SOLVERS` with the velocity measure (m/s)."""
    method, _, acceleration = variant.partition("+")
    return SolverSettings(tolerance=tolerance, max_sweeps=max_sweeps,
                          measure="max_velocity_change", method=method,
                          acceleration=acceleration or "none")


def solver_comparison(n: int = 4000, methods=SOLVERS,
                      tolerances=(1e-2, 1e-3, 1e-4, 1e-5), reference: float = 1e-7,
                      steps: int = 5, cold_start: bool = True, seed: int = 0,
                      max_sweeps: int = 100000) -> tuple[list[SolverPoint], SolverPoint]:
    """Speed against error of the contact solvers on one settled pile, from one state.

    Every run uses the velocity measure (``max_velocity_change``, tolerance in m/s), so the
    tolerance means the same for every method; the error is what a user reads, the floor
    load (mean over the steps, relative to the weight W) and the contact forces, against the
    serial Gauss–Seidel reference at ``reference`` m/s. ``cold_start`` clears the warm-start
    impulses (the force network is built from zero: the hard case); without it the pile is
    stepped on from its settled, warm-started state.
    """
    sim, start, weight = _settled_start(n, seed, 50, 20, cold_start)

    def run_at(variant, tol):
        rows, total, nonconv, floor, key, force = _steps_from(
            sim, start, solver_settings(variant, tol, max_sweeps), steps)
        return (1e3 * total / steps, float(np.mean([s.sweeps for s in rows])), nonconv, floor,
                key, force)

    ms, sweeps, nonconv, floor_ref, key_ref, force_ref = run_at("gauss_seidel", reference)
    ref_point = SolverPoint("gauss_seidel", reference, ms, sweeps, 0.0, 0.0, nonconv)
    points = []
    for method in methods:
        for tol in tolerances:
            ms, sweeps, nonconv, floor, key, force = run_at(method, tol)
            points.append(SolverPoint(method, tol, ms, sweeps, abs(floor - floor_ref) / weight,
                                      _force_error(key, force, key_ref, force_ref), nonconv))
    return points, ref_point


def steps_for(n: int, steps: int) -> int:
    """Timed steps at size n: ``steps`` up to 4k disks, a third at 16k, a fifth (≥ 2) from
    64k (a 64k step at 1e-3 costs about 5 s on 2 cores)."""
    if n <= 4000:
        return steps
    return max(2, steps // 3) if n < 64000 else max(2, steps // 5)


def run_benchmarks(sizes=SIZES, steps: int = 20, tolerance: float = 1e-3,
                   accuracy_size: int = 1000, accuracy_steps: int = 10,
                   progress=None, method: str = "gauss_seidel", solvers_size: int = 1000,
                   solvers_tolerances=(1e-3, 1e-4), solvers_steps: int = 5) -> dict:
    """The whole benchmark as one JSON-ready dict: machine, scene, sizes, accuracy."""
    import os
    import platform

    t0 = time.perf_counter()
    warm_up((method,) + (SOLVERS if solvers_size else ()))
    results = []
    for n in sizes:
        res = bench_size(n, steps=steps_for(n, steps), tolerance=tolerance, method=method)
        results.append(asdict(res))
        if progress is not None:
            progress(res)
    acc, ref = accuracy(accuracy_size, steps=accuracy_steps) if accuracy_size else ([], None)
    points, solver_ref = (solver_comparison(solvers_size, tolerances=solvers_tolerances,
                                            steps=solvers_steps, cold_start=False)
                          if solvers_size else ([], None))
    return {
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "scene": {"d_min": D_MIN, "d_max": D_MAX, "mu_s": MU_S, "wall_mu_s": 0.0, "dt": DT,
                  "theta": 0.5, "measure": SolverSettings().measure},
        "sizes": results,
        "accuracy": {"n_disks": accuracy_size, "steps": accuracy_steps,
                     "reference": asdict(ref) if ref else None,
                     "tolerances": [asdict(a) for a in acc]},
        "solvers": {"n_disks": solvers_size, "steps": solvers_steps, "cold_start": False,
                    "reference": asdict(solver_ref) if solver_ref else None,
                    "points": [asdict(p) for p in points]},
        "wall_s": time.perf_counter() - t0,
    }


@contextmanager
def capturing_local_problems():
    """Within the block, every step's local problems and warm-started bodies are copied into
    the yielded dict (``"p"``: :class:`~slidesim.engine.nlgs.LocalProblems`, ``"b"``:
    :class:`~slidesim.engine.nlgs.Bodies`) before the sweeps: a step's contact problem to solve
    again, as the benchmarks of the sweep do."""
    captured: dict = {}
    original = nlgs.warm_start

    def keep(p, b):
        original(p, b)
        captured["p"] = nlgs.LocalProblems(*(np.array(a, copy=True) for a in p))
        captured["b"] = nlgs.Bodies(*(np.array(a, copy=True) for a in b))

    phases.nlgs.warm_start = keep
    try:
        yield captured
    finally:
        phases.nlgs.warm_start = original


def captured_step(sim):
    """(LocalProblems, Bodies) of the next step of ``sim`` (taken), warm start applied."""
    with capturing_local_problems() as captured:
        sim.step()
    return captured["p"], captured["b"]
