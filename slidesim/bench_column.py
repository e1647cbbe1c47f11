"""The granular column collapse: a hard, dynamic benchmark scene shared with the peer codes.

A column of ``n`` polydisperse disks (radii 0.5–2 m, uniform by area fraction, ρ = 2600
kg/m³), of aspect ratio a = height / width, is deposited against a left wall and a right gate
(:func:`slidesim.packing.dense_packing`) and settles under gravity; the gate is removed and the
column collapses onto a long floor. μ_s = 0.3 everywhere, no rolling friction, no restitution
(e = 0), Δt = 2 ms, θ = 0.5 (or as given). Reported per solver: CPU time per simulated second,
sweeps per step, the largest overlap the run creates beyond the settled packing's (relative to
the mean diameter) and the collapse front (the largest x + r, m) at t = 1, 2, 3, 4 s after
the release.

CPU time is ``time.process_time`` of this process (every thread counted), so a parallel solver
shows its total work; wall time is reported beside it.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from slidesim.bench import solver_settings
from slidesim.packing import dense_packing
from slidesim.simulation import Simulation, SolverSettings

R_MIN, R_MAX = 0.5, 2.0
"""m, the radius range."""
MU = 0.3
DT = 2e-3
"""s."""
FRONT_TIMES = (1.0, 2.0, 3.0, 4.0)
"""s after the release."""


@dataclass
class CollapseResult:
    """One collapse run."""

    n_disks: int
    aspect: float
    method: str
    tolerance: float
    dt: float
    theta: float
    simulated_s: float
    cpu_s: float
    wall_s: float
    cpu_per_simulated_s: float
    sweeps_per_step: float
    nonconverged_steps: int
    max_overlap_rel: float  # largest overlap created by the run / mean diameter
    initial_overlap_rel: float  # the settled packing's own largest overlap / mean diameter
    front_m: list  # collapse front at FRONT_TIMES, m (x of the left wall = 0)
    front_initial_m: float


def column(n: int, aspect: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """Disks of a column of aspect ``aspect`` deposited on y = 0 between x = 0 and the width."""
    mean_area = math.pi * (R_MIN ** 2 + R_MIN * R_MAX + R_MAX ** 2) / 3.0
    area = n * mean_area / 0.82  # a dense random packing of disks
    width = max(math.sqrt(area / aspect), 4.0 * R_MAX)
    x, r = dense_packing(n, 2 * R_MIN, 2 * R_MAX, width=width, seed=seed)
    return x, r, width


def _scene(x, r, width, settings, dt, theta, gate: bool) -> Simulation:
    sim = Simulation(dt=dt, theta=theta, solver=settings)
    sim.add_domain("grains", mu_s=MU)
    height = 3.0 * float((x[:, 1] + r).max())
    lines = {"floor": [(0.0, 0.0), (width + 40.0 * height, 0.0)],
             "left": [(0.0, height), (0.0, 0.0)]}
    if gate:
        lines["gate"] = [(width, 0.0), (width, height)]
    for name, points in lines.items():
        sim.add_line(name, points)
        sim.set_interaction("grains", name, mu_s=MU)
    sim.add_disks("grains", x=x, r=r)
    return sim


def settled_column(n: int, aspect: float, seed: int = 0, settle_s: float = 1.0,
                   dt: float = DT) -> tuple[np.ndarray, np.ndarray, float]:
    """The column settled behind its gate (serial Gauss–Seidel, 1e-2 m/s, ≤ 500 sweeps):
    x, r, width. Its velocities are dropped: the release starts from rest."""
    x, r, width = column(n, aspect, seed)
    sim = _scene(x, r, width, SolverSettings(tolerance=1e-2, max_sweeps=500,
                                             measure="max_velocity_change"), dt, 0.5, True)
    sim.run(duration=settle_s)
    return sim.disks.x.copy(), r, width


def collapse(state, variant: str = "gauss_seidel", tolerance: float = 1e-3,
             max_sweeps: int = 1000, dt: float = DT, theta: float = 0.5,
             duration: float = max(FRONT_TIMES), aspect: float = float("nan")) -> CollapseResult:
    """Release a settled column (``state`` from :func:`settled_column`) and time the run."""
    x, r, width = state
    sim = _scene(x, r, width, solver_settings(variant, tolerance, max_sweeps), dt, theta, False)
    mean_d = 2.0 * float(r.mean())
    initial_overlap = _max_overlap(x, r)
    front0 = float((x[:, 0] + r).max())
    fronts = []
    sweeps = 0
    steps = 0
    worst = 0.0
    next_front = 0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    while sim.t < duration - 0.5 * dt:
        stats = sim.step()
        sweeps += stats.sweeps
        steps += 1
        worst = max(worst, stats.max_overlap)
        while next_front < len(FRONT_TIMES) and sim.t >= FRONT_TIMES[next_front] - 0.5 * dt:
            fronts.append(float((sim.disks.x[:, 0] + sim.disks.r).max()))
            next_front += 1
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    return CollapseResult(
        n_disks=len(r), aspect=aspect, method=variant, tolerance=tolerance, dt=dt, theta=theta,
        simulated_s=sim.t, cpu_s=cpu, wall_s=wall, cpu_per_simulated_s=cpu / sim.t,
        sweeps_per_step=sweeps / max(steps, 1), nonconverged_steps=sim.nonconverged_steps,
        max_overlap_rel=max(worst - initial_overlap, 0.0) / mean_d,
        initial_overlap_rel=initial_overlap / mean_d, front_m=fronts, front_initial_m=front0)


def _max_overlap(x, r) -> float:
    from scipy.spatial import cKDTree

    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return max(0.0, float(np.max(r[pairs[:, 0]] + r[pairs[:, 1]] - d)))


def run(sizes=(500, 2000), aspects=(1.0, 4.0), variants=("gauss_seidel",),
        tolerance: float = 1e-3, dt: float = DT, theta: float = 0.5, seed: int = 0,
        duration: float = max(FRONT_TIMES), progress=None) -> list[dict]:
    """Every (size, aspect, variant): a list of :class:`CollapseResult` dicts."""
    out = []
    for n in sizes:
        for aspect in aspects:
            state = settled_column(n, aspect, seed=seed, dt=dt)
            for variant in variants:
                res = collapse(state, variant, tolerance, dt=dt, theta=theta,
                               duration=duration, aspect=aspect)
                out.append(asdict(res))
                if progress is not None:
                    progress(res)
    return out
