"""What stopping a stalled step early costs: the velocity error of the capped steps of a run.

``python benchmarks/stall_study.py CASE CACHE_DIR [--steps 5] [--until 40] [--reference 20000]``

Runs CASE's prepared scene (from the preparation cache in CACHE_DIR, its triggers installed)
and, at each of the first ``--steps`` steps whose sweeps stop at ``max_sweeps`` without
converging, solves that step's contact problem again from the same warm start:

- as the run did (to ``max_sweeps``);
- with ``stall_sweeps`` W for W in ``--windows`` (stopping at a window of W sweeps that cut the
  measure by less than 10 %);
- to ``--reference`` sweeps at tolerance 0, the reference.

It prints one JSON line per step and variant: sweeps, the final measure, and the largest
difference of a disk's velocity (m/s) and spin × radius (m/s) from the reference's, also in
units of the step's tolerance. The run itself goes on with the case's own settings.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np

from slidesim import step as phases
from slidesim.bench import capturing_local_problems
from slidesim.case import load_case
from slidesim.engine import gauss_seidel, nlgs
from slidesim.run import scene_from_case


def solve_copy(p0, b0, params):
    """Solve a copy of the step's (p, b); returns (sweeps, measure, converged, v, ω, s CPU)."""
    p = nlgs.LocalProblems(*(a.copy() for a in p0))
    b = nlgs.Bodies(*(a.copy() for a in b0))
    start = time.thread_time()
    sweeps, measure, converged = gauss_seidel.solve(p, b, params, gauss_seidel.SERIAL,
                                                    np.zeros(0, np.int64))
    return sweeps, measure, converged, b.v, b.omega, time.thread_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case")
    parser.add_argument("cache_dir")
    parser.add_argument("--steps", type=int, default=5, help="capped steps to study")
    parser.add_argument("--until", type=float, default=40.0, help="simulated seconds at most")
    parser.add_argument("--windows", default="50,100,200")
    parser.add_argument("--reference", type=int, default=20000, help="sweeps of the reference")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    scene = scene_from_case(load_case(args.case), cache_dir=args.cache_dir, progress=False)
    sim = scene.sim
    settings = sim.solver
    measure = nlgs.MEASURES[settings.measure]
    found = 0
    with capturing_local_problems() as captured:
        while sim.t < args.until and found < args.steps:
            for hook in scene.hooks:
                hook(sim)
            v_start = sim.disks.v.copy()
            stats = sim.step()
            if stats.converged or stats.sweeps < settings.max_sweeps:
                continue
            found += 1
            p0, b0 = captured["p"], captured["b"]
            tolerance = phases.step_tolerance(settings, v_start)
            base = (tolerance, settings.max_sweeps, settings.min_sweeps, measure,
                    settings.symmetric, settings.relaxation)
            ref = solve_copy(p0, b0, nlgs.SolverParams(0.0, args.reference, 1, measure,
                                                        settings.symmetric,
                                                        settings.relaxation))
            variants = [("cap", nlgs.SolverParams(*base))]
            variants += [(f"stall {w}", nlgs.SolverParams(*base, int(w)))
                         for w in args.windows.split(",")]
            r = b0.r
            for name, params in variants:
                sweeps, final, converged, v, omega, cpu = solve_copy(p0, b0, params)
                dv = float(np.abs(v - ref[3]).max())
                dspin = float(np.abs((omega - ref[4]) * r).max())
                print(json.dumps({
                    "t_s": round(sim.t, 4), "contacts": int(p0.active.sum()),
                    "tolerance_mps": tolerance, "variant": name, "sweeps": int(sweeps),
                    "measure_mps": final, "converged": bool(converged),
                    "velocity_error_mps": dv, "spin_error_mps": dspin,
                    "error_in_tolerances": max(dv, dspin) / tolerance, "cpu_s": round(cpu, 4),
                    "reference_measure_mps": ref[1]}), flush=True)


if __name__ == "__main__":
    main()
