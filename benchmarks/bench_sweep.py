"""The Gauss–Seidel sweep alone: contact updates per second on one step of a settled pile.

``python benchmarks/bench_sweep.py [--disks 16000] [--sweeps 50] [--repeats 15]``
``python benchmarks/bench_sweep.py --case cases/jiufengershan/quick.yaml --cache-dir DIR``

Builds the benchmark pile of ``slidesim bench`` (``slidesim.bench.bench_pile``; frictional, no
rolling friction, no bonds), or with ``--case`` the case's prepared slab (from the preparation
cache in ``--cache-dir``: cemented bonds, rolling friction, at rest, dry, after ``--steps``
steps), takes the local problems and warm-started velocities of one step, and times
``--sweeps`` serial sweeps from that same state ``--repeats`` times, printing the fastest in CPU
time of this thread (``time.thread_time``: a shared machine's other processes do not count,
though they still share the caches), in milliseconds and in million contact updates per second, with a checksum of the
impulses (equal between two commits that sweep the same bits). Run it at two commits to compare
the kernel; the sweep count is fixed (tolerance 0), so both do the same work.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from slidesim.bench import bench_pile, captured_step
from slidesim.engine import nlgs

from slidesim.engine.domain_gs import DOMAINS, disk_domains
from slidesim.engine.gauss_seidel import SERIAL, SLABS
from slidesim.engine.gauss_seidel import solve as _solve


def serial_solve(p, b, params, x=None):
    """The step's sweeps in contact order, or by slabs of the positions ``x`` if given."""
    if x is None:
        return _solve(p, b, params, SERIAL, np.zeros(0, np.int64))
    return _solve(p, b, params, SLABS, disk_domains(x, DOMAINS))


def case_slab(case_path: str, cache_dir: str, steps: int):
    """The prepared slab of a case (dry, no triggers) after ``steps`` steps."""
    from slidesim.case import load_case
    from slidesim.scene.prepare import prepare

    sim = prepare(load_case(case_path), cache_dir=cache_dir).sim
    for _ in range(steps):
        sim.step()
    return sim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--disks", type=int, default=16000)
    parser.add_argument("--sweeps", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--measure", choices=sorted(nlgs.MEASURES), default="mean_impulse_change",
                        help="the convergence measure the sweeps compute (the case files' "
                        "default: max_velocity_change)")
    parser.add_argument("--slabs", action="store_true",
                        help="the domain-decomposed sweep (domain_gauss_seidel) on all threads, "
                        "timed in wall time (a quiet machine is needed)")
    parser.add_argument("--case", help="a case file: sweep its prepared slab instead of the pile")
    parser.add_argument("--cache-dir", help="the case's preparation cache (with --case)")
    parser.add_argument("--steps", type=int, default=5,
                        help="steps of the slab before the one swept (with --case)")
    args = parser.parse_args()
    sim = (case_slab(args.case, args.cache_dir, args.steps) if args.case
           else bench_pile(args.disks))
    n_disks = len(sim.disks.r)
    p0, b0 = captured_step(sim)
    params = nlgs.SolverParams(0.0, args.sweeps, 1, nlgs.MEASURES[args.measure], False, 1.0)

    x = sim.disks.x if args.slabs else None
    clock = time.perf_counter if args.slabs else time.thread_time

    def once():
        p = nlgs.LocalProblems(*(a.copy() for a in p0))
        b = nlgs.Bodies(*(a.copy() for a in b0))
        start = clock()
        serial_solve(p, b, params, x)
        return clock() - start, p

    once()  # compile or load the kernels
    best = min(once()[0] for _ in range(args.repeats))
    _, p = once()
    n_active = int(p0.active.sum())
    kind = "slabs, wall" if args.slabs else "serial, thread CPU"
    print(f"{kind}: {n_disks} disks, {n_active} active contacts, {args.sweeps} sweeps: "
          f"{best * 1e3:.2f} ms, {n_active * args.sweeps / best / 1e6:.1f} M updates/s; "
          f"checksum {float(np.abs(p.impulse).sum()):.17g}")


if __name__ == "__main__":
    main()
