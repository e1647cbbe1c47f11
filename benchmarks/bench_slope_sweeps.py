"""Solver sweeps against the state of a prepared slope: the creep of an under-solved slab.

Prepares a case (default ``cases/jiufengershan/medium.yaml``) once per value of
``solver.min_sweeps`` and prints, for each: the CPU time of the preparation, whether its
friction ramp stalled (and the μ_s the stalled lines were held at), the mobilisation T/(μN')
of each line at rest, the slab bonds broken during the creep, and the stillness at rest (max
speed, kinetic energy).

Why (docs/engine.md, "Sweeps in quasi-static packings"): warm-started Gauss–Seidel changes the
impulses of a large packing at rest by a tiny fraction per sweep long before they balance the
loads, so the convergence measure (Σ|Δr|/Σ|r|) is met after ``min_sweeps`` sweeps while the
load is still unbalanced; the slab then creeps. The tolerance cannot tell (the measure is
already small), a floor of sweeps can.

Run: ``python benchmarks/bench_slope_sweeps.py [CASE] --min-sweeps 2 40 [--tolerance T]
[--convergence MEASURE] [--relative-tolerance R] [--max-sweeps M]``
(≈ 2–7 min of CPU per value for medium.yaml). Nothing is cached.
"""

import argparse
import dataclasses
import json
import time
from pathlib import Path

from slidesim.case import load_case
from slidesim.scene.prepare import prepare

ROOT = Path(__file__).resolve().parents[1]


def one(case_path: Path, min_sweeps: int, tolerance: float | None,
        convergence: str | None = None, relative_tolerance: float | None = None,
        max_sweeps: int | None = None) -> dict:
    loaded = load_case(case_path)
    case = loaded.case
    solver = case.solver.model_dump(exclude_unset=True)
    solver["min_sweeps"] = min_sweeps
    if convergence is not None:  # a new measure: its own defaults, unless given below
        solver = {k: v for k, v in solver.items()
                  if k not in ("tolerance", "relative_tolerance", "max_sweeps")}
        solver["convergence"] = convergence
    for key, value in (("tolerance", tolerance), ("relative_tolerance", relative_tolerance),
                       ("max_sweeps", max_sweeps)):
        if value is not None:
            solver[key] = value
    spec = type(case.solver).model_validate(solver)  # the case files' defaults and checks
    if spec.max_sweeps < min_sweeps:
        spec = type(case.solver).model_validate({**solver, "max_sweeps": min_sweeps})
    case = case.model_copy(update={"solver": spec})
    cpu = time.process_time()
    scene = prepare(dataclasses.replace(loaded, case=case), use_cache=False)
    cpu = time.process_time() - cpu
    rel = scene.relaxation
    final = rel.equilibrate or rel.settle
    return {
        "min_sweeps": min_sweeps,
        "tolerance": case.solver.tolerance,
        "convergence": case.solver.convergence,
        "relative_tolerance": case.solver.relative_tolerance,
        "max_sweeps": case.solver.max_sweeps,
        "cpu_s": round(cpu, 1),
        "stalled_at_mu_s": rel.cemented_at_mu_s,
        "mobilisation": rel.mobilisation.get("equilibrate", rel.mobilisation.get("settle")),
        "slab_bonds_broken": rel.bonds_broken,
        "relaxed": final.reached,
        "max_velocity_m_s": final.max_velocity_m_s,
        "kinetic_energy_j": final.kinetic_energy_j,
        "mean_sweeps": final.mean_sweeps,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=ROOT / "cases/jiufengershan/medium.yaml",
                        type=Path)
    parser.add_argument("--min-sweeps", type=int, nargs="+", default=[2, 40])
    parser.add_argument("--tolerance", type=float, default=None,
                        help="solver tolerance (in m/s with --convergence max_velocity_change)")
    parser.add_argument("--convergence", default=None,
                        help="solver convergence measure (default: the case's)")
    parser.add_argument("--relative-tolerance", type=float, default=None,
                        help="solver relative_tolerance (velocity measures)")
    parser.add_argument("--max-sweeps", type=int, default=None, help="solver max_sweeps")
    parser.add_argument("--json", type=Path, default=None, help="write the rows here too")
    args = parser.parse_args()
    rows = []
    for k in args.min_sweeps:
        row = one(args.case, k, args.tolerance, args.convergence, args.relative_tolerance,
                  args.max_sweeps)
        rows.append(row)
        mob = ", ".join(f"{n} {v:.3f}" for n, v in row["mobilisation"].items())
        stall = (", ".join(f"{n} {v:.4f}" for n, v in row["stalled_at_mu_s"].items())
                 or "no stall")
        print(f"min_sweeps {k:4d}  {row['convergence']} {row['tolerance']:.0e}  CPU {row['cpu_s']:7.1f} s  "
              f"ramp: {stall}  T/(μN'): {mob}  slab bonds broken {row['slab_bonds_broken']}  "
              f"at rest: max v {row['max_velocity_m_s']:.1e} m/s, KE {row['kinetic_energy_j']:.1e} J",
              flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
