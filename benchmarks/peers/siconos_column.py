"""The column collapse in Siconos (Moreau–Jean, NSGS), from a packing written by ``run_peers.py``.

    /usr/bin/python3 benchmarks/peers/siconos_column.py PACKING.npz OUT.json [--duration 4]

Siconos' own 2D bodies through its Python API (``siconos.mechanics.collision``): each grain
is a ``Disk`` (q = x, y, θ; mass ρ π r² per metre of thickness, inertia m r²/2) with its
weight as a constant external force; the floor and the left wall are the native
``SpaceFilter``'s plans (infinite lines y = 0 and x = 0), which also finds the disk pairs
(``DiskDiskR``, ``DiskPlanR``) from a spatial hash every step. Non-smooth law
``NewtonImpactFrictionNSL`` (e_n = e_t = 0, μ from the packing), ``MoreauJeanOSI`` θ = 0.5,
``FrictionContact`` in dimension 2 solved by ``SICONOS_FRICTION_2D_NSGS`` with tolerance
``--tolerance`` (Siconos' own error measure, 1e-4 by default) and at most ``--max-iterations``
(1 000, slidesim's sweep cap), Δt of the packing (2 ms).

Measures every step (the positions of all disks): the largest overlap (disk–disk or
disk–line) and the fronts at the packing's front times. CPU time is ``time.process_time`` over
the stepping loop with the measures' own CPU time subtracted.
"""

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import siconos.kernel as sk
import siconos.numerics as sn
from column_scene import Recorder, max_overlap, read_packing
from siconos.mechanics.collision.bodies import Disk
from siconos.mechanics.collision.native import SpaceFilter


def plans_of(packing: dict) -> np.ndarray:
    """(k, 6): each line as a SpaceFilter plan A x + B y + C = 0 (infinite: width 0)."""
    rows = []
    for name, (a, b) in zip(packing["line_names"], packing["lines"]):
        normal = np.array([-(b[1] - a[1]), b[0] - a[0]])
        normal /= np.linalg.norm(normal)
        rows.append([normal[0], normal[1], -float(normal @ a), 0.0, 0.0, 0.0])
    return np.array(rows)


def build(packing: dict, tolerance: float, max_iterations: int, duration: float,
          bbox_factor: int, cell_size: int, sparse: bool = True):
    """The simulation and its disks."""
    rho, g = packing["density"], packing["gravity"]
    nsds = sk.NonSmoothDynamicalSystem(0.0, duration)
    disks = []
    for (xi, yi), ri in zip(packing["x"], packing["r"]):
        mass = rho * math.pi * float(ri) ** 2
        disk = Disk(float(ri), mass, np.array([xi, yi, 0.0]), np.zeros(3))
        disk.setFExtPtr(np.array([0.0, -mass * g, 0.0]))
        nsds.insertDynamicalSystem(disk)
        disks.append(disk)
    osi = sk.MoreauJeanOSI(0.5)
    timedisc = sk.TimeDiscretisation(0.0, packing["dt"])
    problem = sk.FrictionContact(2, sn.SICONOS_FRICTION_2D_NSGS)
    options = problem.numericsSolverOptions()
    options.iparam[sn.SICONOS_IPARAM_MAX_ITER] = max_iterations
    options.dparam[sn.SICONOS_DPARAM_TOL] = tolerance
    problem.setMaxSize(2 * 4 * len(disks))
    if sparse:
        problem.setMStorageType(sn.NM_SPARSE_BLOCK)  # the kernel's default is dense
    finder = SpaceFilter(bbox_factor, cell_size, plans_of(packing))
    law = sk.NewtonImpactFrictionNSL(packing["restitution"], 0.0, packing["mu"], 2)
    finder.insertNonSmoothLaw(law, 0, 0)
    sim = sk.TimeStepping(nsds, timedisc, osi, problem)
    sim.insertInteractionManager(finder)
    return sim, disks, problem


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("packing")
    parser.add_argument("out")
    parser.add_argument("--duration", type=float, default=4.0, help="s")
    parser.add_argument("--tolerance", type=float, default=1e-4)
    parser.add_argument("--max-iterations", type=int, default=1000)
    parser.add_argument("--bbox-factor", type=int, default=3)
    parser.add_argument("--cell-size", type=int, default=4, help="m, the spatial hash's cells")
    parser.add_argument("--dense", action="store_true",
                        help="the kernel's default dense storage of the Delassus matrix")
    parser.add_argument("--checkpoint", type=float, default=0.1,
                        help="s of simulated time between partial reports")
    args = parser.parse_args(argv)

    packing = read_packing(args.packing)
    r = packing["r"]
    dt = packing["dt"]
    sim, disks, problem = build(packing, args.tolerance, args.max_iterations,
                                args.duration + 10 * dt, args.bbox_factor, args.cell_size,
                                sparse=not args.dense)
    mean_d = 2.0 * float(r.mean())
    initial = max_overlap(packing["x"], r)
    recorder = Recorder(packing, tol=0.5 * dt)
    steps = math.ceil(args.duration / dt - 1e-9)
    options = problem.numericsSolverOptions()
    clock = {"cpu0": time.process_time(), "wall0": time.perf_counter()}

    def report(done: int) -> dict:
        """The figures after ``done`` steps, written to ``args.out``."""
        cpu = time.process_time() - clock["cpu0"]
        wall = time.perf_counter() - clock["wall0"]
        simulated = done * dt
        cpu_run = cpu - recorder.cpu_s
        result = {
            "code": "siconos", "n_disks": len(r), "simulated_s": simulated, "steps": done,
            "complete": done == steps, "dt": dt, "theta": 0.5, "tolerance": args.tolerance,
            "max_iterations": args.max_iterations,
            "storage": "dense" if args.dense else "sparse block",
            "iterations_per_step": counts["iterations"] / max(done, 1),
            "capped_steps": counts["capped"], "cpu_s": cpu_run, "cpu_samples_s": recorder.cpu_s,
            "wall_s": wall, "cpu_per_simulated_s": cpu_run / max(simulated, dt),
            "max_overlap_rel": max(recorder.worst - initial, 0.0) / mean_d,
            "max_overlap_abs_rel": recorder.worst / mean_d,
            "initial_overlap_rel": initial / mean_d, "overlap_samples": recorder.samples,
            "front_m": recorder.fronts, "front_t": recorder.front_times,
            "model": "Disk, DiskDiskR/DiskPlanR from SpaceFilter, NewtonImpactFrictionNSL e 0, "
                     "MoreauJeanOSI theta 0.5, FrictionContact 2D NSGS",
        }
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
        return result

    counts = {"iterations": 0, "capped": 0}
    every = max(round(args.checkpoint / dt), 1)
    for done in range(1, steps + 1):
        sim.computeOneStep()
        sim.nextStep()
        counts["iterations"] += options.iparam[sn.SICONOS_IPARAM_ITER_DONE]
        counts["capped"] += int(options.iparam[sn.SICONOS_IPARAM_ITER_DONE] >= args.max_iterations)
        t0 = time.process_time()
        x = np.array([d.q()[:2] for d in disks])
        recorder.cpu_s += time.process_time() - t0  # gathering positions is measurement too
        recorder.sample(sim.startingTime(), x, r)
        if done % every == 0 and done < steps:
            report(done)  # partial figures, should the run be stopped
    result = report(steps)
    print(json.dumps({k: result[k] for k in ("n_disks", "simulated_s", "cpu_s",
                                             "cpu_per_simulated_s", "iterations_per_step",
                                             "capped_steps", "max_overlap_rel", "front_m")}))


if __name__ == "__main__":
    main(sys.argv[1:])
