"""The hard suite's scenes that have no script of their own: speed against error, one command each.

    python benchmarks/hard_suite.py column --disks 200 --tolerances 1e-3,1e-4,1e-5,1e-6
    python benchmarks/hard_suite.py biaxial --disks 1600 --tolerances 1e-3,1e-4 --reference 1e-5
    python benchmarks/hard_suite.py slab-at-rest --case cases/jiufengershan/full.yaml --duration 30

Each writes ``--out``/<scene>.json (one row per solver variant and tolerance: wall and CPU time,
sweeps, the quantity a user reads and its error against the reference) and a speed-against-error
figure beside it. The other scenes of the suite have their own commands (benchmarks/README.md,
"The hard suite"). Run one at a time on a quiet machine: the times are wall-clock and CPU.

- **column**: a column of ``--disks`` touching disks (r = 0.5 m) on a floor, from rest, one
  cold step: the floor's load against the column's weight (exact: the θ-scheme's impulse of
  the weight over Δt), the hardest chain for Gauss–Seidel (O(n²) sweeps).
- **biaxial**: the cemented biaxial test of table 5.1 (μ_s 0.3, μ_r 0.1, σ_a 100 kN/m) on a
  ``--disks`` sample at one pressure: the peak deviator q_peak against the same test at the
  ``--reference`` tolerance (the serial Gauss–Seidel of the protocol, velocity measure).
- **slab-at-rest**: a prepared case's slab (the cached relaxed scene), without its triggers,
  for ``--duration`` s: it should not move. Creep (mean and largest displacement), bonds broken
  and the largest speed, for each tolerance.
"""

from __future__ import annotations

import json
import resource
import time
from pathlib import Path

import click
import numpy as np

from slidesim import bench


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _timed(fn):
    wall, cpu = time.perf_counter(), _cpu()
    out = fn()
    return out, time.perf_counter() - wall, _cpu() - cpu


def figure(rows: list[dict], error_key: str, ylabel: str, title: str, path: Path) -> None:
    """Wall time against error, one line per solver variant, tolerances annotated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for variant in dict.fromkeys(r["variant"] for r in rows):
        pts = [r for r in rows if r["variant"] == variant]
        xs = [r["wall_s"] for r in pts]
        ys = [max(abs(r[error_key]), 1e-9) for r in pts]
        ax.plot(xs, ys, "o-", label=variant)
        for r, x, y in zip(pts, xs, ys):
            ax.annotate(f"{r['tolerance']:.0e}", (x, y), fontsize=6, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def _write(out: str, scene: str, result: dict, error_key: str, ylabel: str, title: str) -> None:
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{scene}.json").write_text(json.dumps(result, indent=1))
    figure(result["rows"], error_key, ylabel, title, folder / f"{scene}.png")
    for r in result["rows"]:
        click.echo(_row_line(r, error_key))
    click.echo(f"{folder / scene}.json, .png")


def _row_line(r: dict, error_key: str) -> str:
    return (f"{r['variant']:>31} {r['tolerance']:8.0e}: {r['wall_s']:8.2f} s wall, "
            f"{r['cpu_s']:8.2f} s CPU, {r['sweeps']:8.0f} sweeps, {error_key} {r[error_key]:.3e}")


def _tolerances(text: str) -> list[float]:
    return [float(t) for t in text.split(",") if t]


@click.group()
def main():
    """The hard suite's own scenes (see the module doc)."""


@main.command()
@click.option("--disks", default=200, show_default=True, type=click.IntRange(2))
@click.option("--tolerances", default="1e-3,1e-4,1e-5,1e-6", show_default=True, help="m/s")
@click.option("--variants", default=",".join(bench.SOLVERS), show_default=True)
@click.option("--max-sweeps", default=200000, show_default=True, type=click.IntRange(1))
@click.option("--out", default="runs/hard_suite", show_default=True, type=click.Path())
def column(disks, tolerances, variants, max_sweeps, out):
    """A column of touching disks on a floor: floor load against the weight, one cold step."""
    from slidesim.simulation import Simulation

    def one(variant, tol):
        sim = Simulation(dt=1e-3, solver=bench.solver_settings(variant, tol, max_sweeps))
        sim.add_domain("rock", mu_s=0.5)
        sim.add_line("floor", [(-5.0, 0.0), (5.0, 0.0)])
        sim.add_disks("rock", x=[(0.0, 0.5 + 1.0 * k) for k in range(disks)], r=0.5)
        stats, wall, cpu = _timed(lambda: sim.run(steps=1))
        weight = float(np.sum(sim.disks.mass)) * 9.81
        floor = sim.line_resultant("floor").normal
        return {"variant": variant, "tolerance": tol, "wall_s": wall, "cpu_s": cpu,
                "sweeps": stats.sweeps, "converged": bool(stats.converged),
                "floor_over_weight": floor / weight, "floor_error": floor / weight - 1.0}

    bench.warm_up(tuple(variants.split(",")))
    rows = []
    for variant in variants.split(","):
        for tol in _tolerances(tolerances):
            rows.append(one(variant, tol))
            click.echo(_row_line(rows[-1], "floor_error"), err=True)  # as they come
    _write(out, f"column_{disks}", {"disks": disks, "rows": rows}, "floor_error",
           "|floor load / weight − 1|", f"{disks}-disk column on a floor, one cold step")


@main.command()
@click.option("--disks", default=1600, show_default=True, type=click.IntRange(50))
@click.option("--pressure", default=0.4e6, show_default=True, type=float, help="N/m")
@click.option("--tolerances", default="1e-2,1e-3", show_default=True,
              help="fractions of the top wall's speed (velocity measure)")
@click.option("--reference", default=1e-4, show_default=True, type=float)
@click.option("--seed", default=1, show_default=True, type=int)
@click.option("--max-sweeps", default=5000, show_default=True, type=click.IntRange(1))
@click.option("--out", default="runs/hard_suite", show_default=True, type=click.Path())
def biaxial(disks, pressure, tolerances, reference, seed, max_sweeps, out):
    """The cemented biaxial peak (table 5.1's parameters) against a tight reference."""
    from dataclasses import replace

    from slidesim.labtests.biaxial import BiaxialSettings, run_biaxial
    from slidesim.labtests.sample import make_sample

    sample = make_sample(disks, seed=seed)
    base = BiaxialSettings(measure="max_velocity_change", max_sweeps=max_sweeps)

    def one(tol):
        settings = replace(base, tolerance=tol)
        res, wall, cpu = _timed(lambda: run_biaxial(sample, pressure, 0.3, 0.1, 1e5, settings))
        return {"variant": "gauss_seidel", "tolerance": tol, "wall_s": wall, "cpu_s": cpu,
                "sweeps": float(res.sweeps_mean), "steps_at_cap": int(res.sweeps_at_cap),
                "q_peak_pa": float(res.q_peak), "eps_q_peak": float(res.eps_q_peak)}

    ref = one(reference)
    rows = [one(t) for t in _tolerances(tolerances)]
    for r in rows + [ref]:
        r["q_peak_error"] = r["q_peak_pa"] / ref["q_peak_pa"] - 1.0
    _write(out, f"biaxial_{disks}", {"disks": disks, "pressure_pa": pressure, "seed": seed,
                                      "reference": ref, "rows": rows},
           "q_peak_error", "|q_peak / q_peak,ref − 1|",
           f"biaxial, {disks} disks, p = {pressure / 1e6:g} MN/m, reference {reference:g} v")


@main.command("slab-at-rest")
@click.option("--case", "case_path", default="cases/jiufengershan/full.yaml", show_default=True,
              type=click.Path(exists=True, dir_okay=False))
@click.option("--duration", default=30.0, show_default=True, type=float, help="s")
@click.option("--tolerances", default="1e-3,1e-4", show_default=True,
              help="m/s, velocity measure, no floor of sweeps")
@click.option("--variants", default="gauss_seidel,gauss_seidel+anderson", show_default=True)
@click.option("--max-sweeps", default=1000, show_default=True, type=click.IntRange(1))
@click.option("--out", default="runs/hard_suite", show_default=True, type=click.Path())
def slab_at_rest(case_path, duration, tolerances, variants, max_sweeps, out):
    """A prepared slab, dry, left alone: creep and bonds broken, per solver setting. The case's
    own settings (its floor of sweeps included) run first, as the reference."""
    from slidesim.case import load_case
    from slidesim.scene.prepare import prepare

    prepared = prepare(load_case(case_path), progress=None)
    start = prepared.sim.state_dict()
    own = prepared.sim.solver

    def one(variant, tol, settings):
        sim = prepared.sim
        sim.load_state_dict(start)
        sim.solver = settings
        x0, bonds0 = sim.disks.x.copy(), sim.bonds.n
        steps = int(round(duration / sim.dt))
        sweeps = 0
        vmax = 0.0

        def go():
            nonlocal sweeps, vmax
            for _ in range(steps):
                sweeps += sim.step().sweeps
                vmax = max(vmax, float(np.abs(sim.disks.v).max()))
        _, wall, cpu = _timed(go)
        d = np.hypot(*(sim.disks.x - x0).T)
        return {"variant": variant, "tolerance": tol, "wall_s": wall, "cpu_s": cpu,
                "sweeps": sweeps / steps, "mean_creep_m": float(d.mean()),
                "max_creep_m": float(d.max()), "bonds_broken": bonds0 - sim.bonds.n,
                "max_speed_m_s": vmax}

    rows = [one(f"case: {own.method} {own.measure}, min_sweeps {own.min_sweeps}",
                own.tolerance, own)]
    for variant in variants.split(","):
        for tol in _tolerances(tolerances):
            rows.append(one(variant, tol, bench.solver_settings(variant, tol, max_sweeps)))
    _write(out, f"slab_at_rest_{Path(case_path).stem}",
           {"case": case_path, "duration_s": duration, "rows": rows}, "mean_creep_m",
           "mean creep of the slab (m)", f"{Path(case_path).name} dry at rest, {duration:g} s")


if __name__ == "__main__":
    main()
