"""The column collapse in YADE (soft-contact DEM), from a packing written by ``run_peers.py``.

    yade -j1 -n -x benchmarks/peers/yade_column.py PACKING.npz OUT.json [--duration 4]

2D: spheres in the plane z = 0 with z translation and x, y rotations blocked
(``blockedDOFs = 'zXY'``); each sphere gets the mass and inertia of a disk of the same radius
per metre of thickness (m = ρ π r², I = m r²/2), as in slidesim and Siconos. The floor and the
left wall are YADE ``wall`` bodies (infinite planes y = 0, x = 0); the gate is absent: the
column is released at t = 0 from the settled packing, at rest.

Contact: ``ViscElMat`` (linear spring and dashpot in parallel, in normal and tangential
directions, Coulomb slider, [Pournin2001]) set by a contact time ``tc`` and restitution
coefficients ``en`` = ``et`` (0 is out of reach of that formula: 0.01 by default); the friction
angle is atan(μ). No local (numerical) damping. ``tc`` defaults to the value that gives a
static overlap of ``--overlap`` (1e-3) mean diameters under the weight of the column at its
base (a disk of mean radius on the floor carrying p d, p = φ ρ g H, φ = 0.82); Δt = tc /
``--steps-per-contact`` (20).

Measures, every ``--sample`` s of simulated time (2 ms, rounded to whole steps): the largest overlap (disk–disk or
disk–wall, from the positions) and the fronts at the packing's front times. CPU time is
``time.process_time`` over ``O.run`` with the samples' own CPU time (gathering the
positions included) subtracted.
"""

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))  # yade sets __file__ to itself

import numpy as np
import yade
from column_scene import Recorder, max_overlap, read_packing
from yade import O, utils
from yade.minieigenHP import Vector3
from yade.wrapper import (
    Bo1_Sphere_Aabb,
    Bo1_Wall_Aabb,
    ForceResetter,
    Ig2_Sphere_Sphere_ScGeom,
    Ig2_Wall_Sphere_ScGeom,
    InsertionSortCollider,
    InteractionLoop,
    Ip2_ViscElMat_ViscElMat_ViscElPhys,
    Law2_ScGeom_ViscElPhys_Basic,
    NewtonIntegrator,
    PyRunner,
    ViscElMat,
)

SOLID_FRACTION = 0.82


def contact_time(packing: dict, overlap: float, en: float) -> float:
    """s: the Pournin contact time whose normal stiffness, k = m (π² + ln² e) / tc², gives an
    overlap of ``overlap`` mean diameters to a disk of mean radius on the floor under p d."""
    x, r = packing["x"], packing["r"]
    height = float((x[:, 1] + r).max())
    r_mean = float(r.mean())
    pressure_per_rho = SOLID_FRACTION * packing["gravity"] * height
    delta = overlap * 2.0 * r_mean
    return math.sqrt(delta * math.pi * r_mean * (math.pi ** 2 + math.log(en) ** 2)
                     / (2.0 * pressure_per_rho))


def build(packing: dict, tc: float, en: float, dt: float):
    """The scene in ``O``: the disks' ids."""
    O.reset()
    rho = packing["density"]
    mat = O.materials.append(ViscElMat(tc=tc, en=en, et=en, density=rho,
                                       frictionAngle=math.atan(packing["mu"])))
    ids = []
    for (xi, yi), ri in zip(packing["x"], packing["r"]):
        body = utils.sphere((float(xi), float(yi), 0.0), float(ri), material=mat)
        body.state.blockedDOFs = "zXY"
        mass = rho * math.pi * float(ri) ** 2
        body.state.mass = mass
        body.state.inertia = Vector3(1.0, 1.0, 1.0) * (0.5 * mass * float(ri) ** 2)
        ids.append(O.bodies.append(body))
    for name, (a, b) in zip(packing["line_names"], packing["lines"]):
        axis = 1 if abs(a[1] - b[1]) < 1e-12 else 0
        if axis == 1 and abs(a[1]) > 1e-12 or axis == 0 and abs(a[0]) > 1e-12:
            raise ValueError(f"line {name}: only the lines x = 0 and y = 0 are built")
        O.bodies.append(utils.wall(0.0, axis=axis, material=mat))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                        [Law2_ScGeom_ViscElPhys_Basic()]),
        NewtonIntegrator(damping=0.0, gravity=(0.0, -packing["gravity"], 0.0)),
    ]
    O.dt = dt
    return ids


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("packing")
    parser.add_argument("out")
    parser.add_argument("--duration", type=float, default=4.0, help="s")
    parser.add_argument("--overlap", type=float, default=1e-3, help="target, mean diameters")
    parser.add_argument("--en", type=float, default=0.01, help="restitution (normal = tangential)")
    parser.add_argument("--tc", type=float, default=None, help="s, contact time (overrides --overlap)")
    parser.add_argument("--steps-per-contact", type=float, default=20.0)
    parser.add_argument("--sample", type=float, default=2e-3, help="s between samples")
    args = parser.parse_args(argv)

    packing = read_packing(args.packing)
    tc = args.tc if args.tc is not None else contact_time(packing, args.overlap, args.en)
    dt = tc / args.steps_per_contact
    ids = build(packing, tc, args.en, dt)
    r = packing["r"]
    mean_d = 2.0 * float(r.mean())
    initial = max_overlap(packing["x"], r)
    every = max(round(args.sample / dt), 1)
    recorder = Recorder(packing, tol=0.5 * every * dt)
    steps = math.ceil(args.duration / dt - 1e-9)

    def positions():
        return np.array([[O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]] for i in ids])

    def sample():
        # the engines run before O.time moves on: the positions are those of O.time + O.dt
        t0 = time.process_time()
        x = positions()
        recorder.cpu_s += time.process_time() - t0  # gathering positions is measurement too
        recorder.sample(O.time + O.dt, x, r)

    O.engines = O.engines + [PyRunner(command="sample()", iterPeriod=every, initRun=False)]
    globals()["sample"] = sample
    cpu0, wall0 = time.process_time(), time.perf_counter()
    O.run(steps, True)
    sample_end = time.process_time()
    x_end = positions()
    recorder.cpu_s += time.process_time() - sample_end
    recorder.sample(O.time, x_end, r)  # the end state (a front time at the last step)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    cpu_run = cpu - recorder.cpu_s
    result = {
        "code": "yade", "version": yade.config.version if hasattr(yade, "config") else "",
        "n_disks": len(r), "simulated_s": O.time, "sample_every_steps": every, "steps": O.iter, "dt": dt, "tc": tc,
        "en": args.en, "et": args.en, "friction_angle": math.atan(packing["mu"]),
        "threads": O.numThreads, "cpu_s": cpu_run, "cpu_samples_s": recorder.cpu_s,
        "wall_s": wall, "cpu_per_simulated_s": cpu_run / O.time,
        "max_overlap_rel": max(recorder.worst - initial, 0.0) / mean_d,
        "max_overlap_abs_rel": recorder.worst / mean_d, "initial_overlap_rel": initial / mean_d,
        "overlap_samples": recorder.samples, "front_m": recorder.fronts,
        "front_t": recorder.front_times,
        "model": "ViscElMat (linear spring-dashpot, Pournin tc/en/et), walls, blockedDOFs zXY, "
                 "disk mass and inertia, NewtonIntegrator damping 0",
    }
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps({k: result[k] for k in ("n_disks", "simulated_s", "dt", "tc", "cpu_s",
                                             "cpu_per_simulated_s", "max_overlap_rel",
                                             "front_m")}))


main(sys.argv[1:])
