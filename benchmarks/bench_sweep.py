"""The Gauss–Seidel sweep alone: contact updates per second on one step of a settled pile.

``python benchmarks/bench_sweep.py [--disks 16000] [--sweeps 50] [--repeats 15]``

Builds the benchmark pile of ``slidesim bench`` (``slidesim.bench.bench_pile``), takes the local
problems and warm-started velocities of one step, and times ``--sweeps`` serial sweeps from that
same state ``--repeats`` times, printing the fastest (the least disturbed by the rest of the
machine), in milliseconds and in million contact updates per second, with a checksum of the
impulses (equal between two commits that sweep the same bits). Run it at two commits to compare
the kernel; the sweep count is fixed (tolerance 0), so both do the same work.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from slidesim import step as phases
from slidesim.bench import bench_pile
from slidesim.engine import nlgs

try:
    from slidesim.engine.gauss_seidel import solve as _solve

    def serial_solve(p, b, params):
        return _solve(p, b, params, False)
except ImportError:  # before commit 49640c3 the serial driver was nlgs.solve
    serial_solve = nlgs.solve


def captured_step(n_disks: int):
    """(LocalProblems, Bodies) of one step of the settled pile, warm start applied."""
    sim = bench_pile(n_disks)
    captured = {}
    original = nlgs.warm_start

    def keep(p, b):
        original(p, b)
        captured["p"] = nlgs.LocalProblems(*(np.array(a, copy=True) for a in p))
        captured["b"] = nlgs.Bodies(*(np.array(a, copy=True) for a in b))

    phases.nlgs.warm_start = keep
    try:
        sim.step()
    finally:
        phases.nlgs.warm_start = original
    return captured["p"], captured["b"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--disks", type=int, default=16000)
    parser.add_argument("--sweeps", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    p0, b0 = captured_step(args.disks)
    params = nlgs.SolverParams(0.0, args.sweeps, 1, nlgs.MEAN_IMPULSE_CHANGE, False, 1.0)

    def once():
        p = nlgs.LocalProblems(*(a.copy() for a in p0))
        b = nlgs.Bodies(*(a.copy() for a in b0))
        start = time.perf_counter()
        serial_solve(p, b, params)
        return time.perf_counter() - start, p

    once()  # compile or load the kernels
    best = min(once()[0] for _ in range(args.repeats))
    _, p = once()
    n_active = int(p0.active.sum())
    print(f"{args.disks} disks, {n_active} active contacts, {args.sweeps} sweeps: "
          f"{best * 1e3:.2f} ms, {n_active * args.sweeps / best / 1e6:.1f} M updates/s; "
          f"checksum {float(np.abs(p.impulse).sum()):.17g}")


if __name__ == "__main__":
    main()
