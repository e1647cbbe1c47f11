"""Creep of a prepared slab at rest, dry, under one stopping rule: what the solver's error alone
moves it by.

    python benchmarks/creep_study.py CASE RULE [--duration 5] [--out rows.jsonl]

RULE is ``measure:tolerance[:relative_tolerance[:min_sweeps[:max_sweeps]]]`` with a measure of
``slidesim.solver_settings`` (``rms_velocity_change:1e-5:1e-3``, ``max_velocity_change:1e-5``,
``mean_impulse_change:5e-3:0:40``). The case's cached relaxed scene is loaded (prepared with
the case's own settings when not cached), its triggers are not installed, and the slab is
stepped for ``--duration`` s under RULE. A slab at rest should not move: every metre of creep
is solver error. One JSON line per run (appended to ``--out``): CPU s, sweeps a step, the
disks' mean speed in each second, their mean and largest displacement, the lines'
mobilisation |T|/(μN) at the start and the end, bonds broken, steps at the cap.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import click
import numpy as np


def parse_rule(text: str) -> dict:
    """``measure:tol[:rel[:min[:max]]]`` → SolverSettings keywords."""
    parts = text.split(":")
    keys = ("measure", "tolerance", "relative_tolerance", "min_sweeps", "max_sweeps")
    kinds = (str, float, float, int, int)
    if not 2 <= len(parts) <= len(keys):
        raise click.BadParameter(f"{text!r}: give measure:tolerance[:relative[:min[:max]]]")
    return {k: f(p) for k, f, p in zip(keys, kinds, parts)}


@click.command()
@click.argument("case_path", type=click.Path(exists=True, dir_okay=False))
@click.argument("rule")
@click.option("--duration", default=5.0, show_default=True, type=float, help="s")
@click.option("--out", default=None, type=click.Path(), help="append the row to this JSONL file")
def main(case_path, rule, duration, out):
    """Creep of CASE's prepared slab at rest under RULE (see the module doc)."""
    from slidesim.case import load_case
    from slidesim.scene.prepare import prepare
    from slidesim.scene.relax.lines import line_mobilisation

    keywords = parse_rule(rule)
    keywords.setdefault("relative_tolerance", 0.0)
    keywords.setdefault("min_sweeps", 1)
    keywords.setdefault("max_sweeps", 1000)
    prepared = prepare(load_case(case_path), progress=None)
    sim = prepared.sim
    sim.solver = dataclasses.replace(sim.solver, **keywords)
    sim.step()  # one step to have line resultants under the rule (counted below too)
    mobilisation_start = line_mobilisation(sim)
    x0, bonds0 = sim.disks.x.copy(), sim.bonds.n
    steps_per_second = int(round(1.0 / sim.dt))
    steps = int(round(duration / sim.dt))
    sweeps, capped, speeds, second = 0, 0, [], []
    cpu = time.process_time()
    for k in range(steps):
        stats = sim.step()
        sweeps += stats.sweeps
        capped += not stats.converged
        second.append(float(np.hypot(*sim.disks.v.T).mean()))
        if (k + 1) % steps_per_second == 0:
            speeds.append(float(np.mean(second)))
            second = []
    cpu = time.process_time() - cpu
    moved = np.hypot(*(sim.disks.x - x0).T)
    row = {"case": Path(case_path).name, "n_disks": int(sim.disks.n), "rule": rule,
           "duration_s": duration, "dt_s": sim.dt, "cpu_s": cpu, "sweeps": sweeps / steps,
           "steps_at_cap": capped, "mean_speed_by_second_m_s": speeds,
           "mean_creep_m": float(moved.mean()), "max_creep_m": float(moved.max()),
           "mobilisation_start": mobilisation_start, "mobilisation_end": line_mobilisation(sim),
           "bonds_broken": int(bonds0 - sim.bonds.n)}
    line = json.dumps(row)
    click.echo(line)
    if out:
        with open(out, "a") as f:
            f.write(line + "\n")


if __name__ == "__main__":
    main()
