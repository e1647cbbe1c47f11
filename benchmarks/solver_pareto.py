"""Speed against error of the contact solvers on a settled pile: JSON and a Pareto figure.

    python benchmarks/solver_pareto.py --n 1000 --start cold --out docs/figures/benchmarks
    python benchmarks/solver_pareto.py --n 4000 --start warm --tolerances 1e-2,1e-3,1e-4

Every solver variant of ``slidesim.bench.SOLVERS`` runs the same steps from the same settled
state at each velocity tolerance (m/s); the error is the floor load's distance to a serial
Gauss–Seidel reference at ``--reference`` m/s, relative to the pile's weight
(``slidesim.bench.solver_comparison``). Run it alone on the machine: the times are wall-clock.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import click

from slidesim import bench


def figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for variant in bench.SOLVERS:
        pts = [p for p in result["points"] if p["method"] == variant]
        if not pts:
            continue
        ax.plot([p["step_ms"] for p in pts], [max(p["floor_error_reference"], 1e-7) for p in pts],
                "o-", label=variant)
        for p in pts:
            ax.annotate(f"{p['tolerance']:.0e}", (p["step_ms"], max(p["floor_error_reference"], 1e-7)),
                        fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per step (ms), 2 cores")
    ax.set_ylabel("|floor load − reference| / weight")
    ref = result["reference"]
    ax.set_title(f"{result['n_disks']}-disk pile, {result['start']} start, {result['steps']} steps; "
                 f"reference GS {ref['tolerance']:.0e} m/s", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)


@click.command()
@click.option("--n", "n_disks", default=1000, show_default=True, type=click.IntRange(10))
@click.option("--start", type=click.Choice(["cold", "warm"]), default="cold", show_default=True,
              help="cold: warm-start impulses cleared (the network is built from zero).")
@click.option("--tolerances", default="1e-2,1e-3,1e-4,1e-5", show_default=True)
@click.option("--reference", default=1e-7, show_default=True, type=float, help="m/s")
@click.option("--steps", default=5, show_default=True, type=click.IntRange(1))
@click.option("--out", default="docs/figures/benchmarks", show_default=True, type=click.Path())
def main(n_disks, start, tolerances, reference, steps, out):
    tols = tuple(float(t) for t in tolerances.split(","))
    bench.warm_up(bench.SOLVERS)
    t0 = time.perf_counter()
    points, ref = bench.solver_comparison(n_disks, tolerances=tols, reference=reference,
                                          steps=steps, cold_start=start == "cold")
    result = {"n_disks": n_disks, "start": start, "steps": steps,
              "reference": asdict(ref), "points": [asdict(p) for p in points],
              "wall_s": time.perf_counter() - t0}
    stem = Path(out) / f"solvers_{n_disks}_{start}"
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_suffix(".json").write_text(json.dumps(result, indent=1))
    figure(result, stem.with_suffix(".png"))
    click.echo(f"{stem}.json, {stem}.png ({result['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
