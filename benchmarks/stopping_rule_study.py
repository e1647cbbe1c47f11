"""Stopping rules against a tight reference on the quick case's failure and avalanche:
``python benchmarks/stopping_rule_study.py OUT [--start 40] [--end 70] [--only NAME,...]``.

The case (cases/jiufengershan/quick.yaml) is run with its own settings to ``--start`` seconds
of its water-table rise (just before it fails), with a checkpoint. Each variant below then
resumes that same checkpoint with only the solver's stopping rule replaced (measure,
tolerance, floor and cap of sweeps; Δt and the laws unchanged) and runs to ``--end`` seconds
(the case fails at about 44 s and peaks at about 58 s; None: to the deposit's equilibrium,
hours for the tight reference). So every variant starts from the same bits and differs only in
how the rise near failure and the avalanche are solved. One JSON line per variant goes to
OUT/study.jsonl: its settings, CPU time, steps, mean sweeps a step, steps at the cap, and the
figures a user reads (critical water height, peak speeds, travel of the front and of the centre
of mass by the end time), whose errors are then taken against the variant named ``reference``.

Outside CI; each variant costs minutes (the reference most).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from pathlib import Path

import numpy as np
from scipy import stats

from slidesim.case import load_case
from slidesim.run import run_scene, scene_from_case

CASE = Path(__file__).resolve().parents[1] / "cases" / "jiufengershan" / "quick.yaml"

VARIANTS = {
    # the case's own rule (mean measure, floor 80)
    "case_mean5e-3_floor80": dict(measure="mean_impulse_change", tolerance=5e-3,
                                  min_sweeps=80, max_sweeps=200),
    # the case's rule perturbed by 2 % in its tolerance: how far a run moves by chaos alone
    "case_perturbed_mean4.9e-3_floor80": dict(measure="mean_impulse_change", tolerance=4.9e-3,
                                              min_sweeps=80, max_sweeps=200),
    "mean5e-3_floor160": dict(measure="mean_impulse_change", tolerance=5e-3,
                              min_sweeps=160, max_sweeps=400),
    "mean1e-3_floor2": dict(measure="mean_impulse_change", tolerance=1e-3,
                            min_sweeps=2, max_sweeps=1000),
    "max1e-4_floor2": dict(measure="max_velocity_change", tolerance=1e-4,
                           min_sweeps=2, max_sweeps=1000),
    "rms1e-4_floor2": dict(measure="rms_velocity_change", tolerance=1e-4,
                           min_sweeps=2, max_sweeps=1000),
    "rms3e-5_floor2": dict(measure="rms_velocity_change", tolerance=3e-5,
                           min_sweeps=2, max_sweeps=1000),
    "rms1e-4_rel1e-3": dict(measure="rms_velocity_change", tolerance=1e-4,
                            relative_tolerance=1e-3, min_sweeps=2, max_sweeps=1000),
    "rms1e-4_rel1e-2": dict(measure="rms_velocity_change", tolerance=1e-4,
                            relative_tolerance=1e-2, min_sweeps=2, max_sweeps=1000),
    "rms1e-5_rel1e-3": dict(measure="rms_velocity_change", tolerance=1e-5,
                            relative_tolerance=1e-3, min_sweeps=2, max_sweeps=1000),
    "rms1e-4_rel3e-4": dict(measure="rms_velocity_change", tolerance=1e-4,
                            relative_tolerance=3e-4, min_sweeps=2, max_sweeps=1000),
    "rms1e-5_floor2": dict(measure="rms_velocity_change", tolerance=1e-5,
                           min_sweeps=2, max_sweeps=1000),
    "max1e-5_rel1e-3": dict(measure="max_velocity_change", tolerance=1e-5,
                            relative_tolerance=1e-3, min_sweeps=2, max_sweeps=1000),
    "max1e-4_rel1e-3": dict(measure="max_velocity_change", tolerance=1e-4,
                            relative_tolerance=1e-3, min_sweeps=2, max_sweeps=1000),
    "max1e-4_rel1e-2": dict(measure="max_velocity_change", tolerance=1e-4,
                            relative_tolerance=1e-2, min_sweeps=2, max_sweeps=1000),
    "max1e-4_rel3e-3": dict(measure="max_velocity_change", tolerance=1e-4,
                            relative_tolerance=3e-3, min_sweeps=2, max_sweeps=1000),
    # the tight reference: 4x the case's floor of sweeps, a 10x tighter velocity measure than
    # any variant, and 5x the variants' cap
    "reference": dict(measure="rms_velocity_change", tolerance=1e-6,
                      min_sweeps=320, max_sweeps=1000),
}

FIGURES = ("critical_water_height_m", "max_velocity_mps", "max_mean_velocity_mps",
           "runout_front_m", "runout_com_m")


def base_checkpoint(out: Path, start: float, case: Path = CASE) -> Path:
    """The case run with its own settings to ``start`` s (reused if present)."""
    base = out / "base"
    if not (base / "checkpoint.npz").exists():
        scene = scene_from_case(load_case(case), progress=False)
        run_scene(scene, base, until=start, vtk=False, progress=False, figures=False,
                  overwrite=True)
    return base


class Kick:
    """Member ``m`` > 0 of a variant's ensemble: before its first step every disk's velocity
    gets a seeded N(0, (1 nm/s)²) perturbation, a trillionth of the avalanche's speeds. How far
    the members then spread is the chaos of the flow, which no stopping rule removes."""

    def __init__(self, member: int):
        self.rng = np.random.default_rng(member)
        self.done = False

    def __call__(self, sim) -> None:
        if not self.done:
            sim.disks.v += self.rng.normal(0.0, 1e-9, sim.disks.v.shape)
            self.done = True


def run_variant(out: Path, base: Path, name: str, settings: dict, end: float | None,
                member: int = 0, case: Path = CASE) -> dict:
    folder = out / (name if member == 0 else f"{name}.m{member}")
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(base, folder)
    scene = scene_from_case(load_case(case), progress=False)
    scene.sim.solver = dataclasses.replace(scene.sim.solver, **settings)
    if member:
        scene.hooks.append(Kick(member))
    cpu = time.process_time()
    wall = time.perf_counter()
    result = run_scene(scene, folder, resume=True, until=end, vtk=False, progress=False,
                       figures=False)
    cpu = time.process_time() - cpu
    wall = time.perf_counter() - wall
    summary = json.loads((folder / "summary.json").read_text())
    before = json.loads((base / "summary.json").read_text())
    steps = summary["n_steps"] - before["n_steps"]
    sweeps = summary["mean_sweeps"] * summary["n_steps"] - before["mean_sweeps"] * before["n_steps"]
    row = {"variant": name, "member": member, "settings": settings, "cpu_s": round(cpu, 1),
           "wall_s": round(wall, 1), "status": result.status, "steps": steps,
           "sweeps_per_step": round(sweeps / max(steps, 1), 1),
           "nonconverged_steps": summary["nonconverged_steps"] - before["nonconverged_steps"]}
    row.update({k: summary.get(k) for k in FIGURES})
    return row


def table(rows: list[dict]) -> str:
    """Markdown: each variant's cost and its figures' errors against ``reference``."""
    ref = next(r for r in rows if r["variant"] == "reference")
    head = ("| stopping rule | CPU (s) | sweeps/step | at the cap | h_c (m) | peak speed (m/s) | "
            "peak mean speed (m/s) | front travel (m) | CoM travel (m) |")
    lines = [head, "| --- |" + " ---: |" * 8]
    for r in rows:
        cells = [r["variant"], f"{r['cpu_s']:.0f}", f"{r['sweeps_per_step']:.1f}",
                 str(r["nonconverged_steps"])]
        for key in FIGURES:
            value, exact = r[key], ref[key]
            if value is None:
                cells.append("—")
            elif r is ref:
                cells.append(f"{value:.4g}")
            else:
                cells.append(f"{value:.4g} ({100 * (value - exact) / exact:+.1f} %)")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ensemble_table(rows: list[dict]) -> str:
    """Markdown: per variant, the mean over its members and the Student-t 95 % half-width."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(r["variant"], []).append(r)
    lines = ["| stopping rule | members | CPU (s) | sweeps/step | " + " | ".join(FIGURES) + " |",
             "| --- |" + " ---: |" * (3 + len(FIGURES))]
    for name, members in groups.items():
        cells = [name, str(len(members)), f"{np.mean([m['cpu_s'] for m in members]):.0f}",
                 f"{np.mean([m['sweeps_per_step'] for m in members]):.1f}"]
        for key in FIGURES:
            values = np.array([m[key] for m in members if m[key] is not None], float)
            if values.size == 0:
                cells.append("—")
            elif values.size == 1:
                cells.append(f"{values[0]:.4g}")
            else:
                half = stats.t.ppf(0.975, values.size - 1) * values.std(ddof=1) / np.sqrt(values.size)
                cells.append(f"{values.mean():.4g} ± {half:.2g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--case", type=Path, default=CASE,
                        help="the case (default quick.yaml; a study's rows must share the "
                        "case file that wrote its base checkpoint)")
    parser.add_argument("--start", type=float, default=40.0)
    parser.add_argument("--end", type=float, default=70.0)
    parser.add_argument("--only", default="")
    parser.add_argument("--members", default="0",
                        help="ensemble members to run, e.g. 1,2,3 (0: unperturbed)")
    parser.add_argument("--table", nargs="*", type=Path, metavar="JSONL",
                        help="print the markdown table of these study.jsonl files and stop")
    args = parser.parse_args()
    if args.table is not None:
        files = args.table or [args.out / "study.jsonl"]
        rows = [json.loads(line) for f in files for line in f.read_text().splitlines() if line]
        print(table([r for r in rows if r.get("member", 0) == 0]))
        print()
        print(ensemble_table(rows))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    base = base_checkpoint(args.out, args.start, args.case)
    names = [n for n in args.only.split(",") if n] or list(VARIANTS)
    for name in names:
        for member in (int(m) for m in args.members.split(",")):
            row = run_variant(args.out, base, name, VARIANTS[name], args.end, member,
                              args.case)
            row["start_s"], row["end_s"] = args.start, args.end
            with open(args.out / "study.jsonl", "a") as f:
                f.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
