"""The granular column collapse (``slidesim/bench_column.py``) for every solver variant.

    python benchmarks/column_collapse.py --sizes 500,2000 --aspects 1,4 --out runs/column.json
    python benchmarks/column_collapse.py --sizes 8000 --aspects 1 --variants gauss_seidel,coloured_gauss_seidel+anderson

Prints one line per run (CPU s per simulated second, sweeps per step, largest overlap created,
front at 1–4 s) and writes them all as JSON. Run it alone on the machine.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from slidesim import bench, bench_column


@click.command()
@click.option("--sizes", default="500,2000", show_default=True)
@click.option("--aspects", default="1,4", show_default=True)
@click.option("--variants", default=",".join(bench.SOLVERS), show_default=True)
@click.option("--tolerance", default=1e-3, show_default=True, type=float, help="m/s")
@click.option("--theta", default=0.5, show_default=True, type=float)
@click.option("--duration", default=4.0, show_default=True, type=float, help="s")
@click.option("--out", default="runs/column_collapse.json", show_default=True, type=click.Path())
def main(sizes, aspects, variants, tolerance, theta, duration, out):
    def progress(res):
        fronts = ", ".join(f"{f:.1f}" for f in res.front_m)
        click.echo(f"n {res.n_disks:>5} a {res.aspect:g} {res.method:>31}: "
                   f"{res.cpu_per_simulated_s:8.1f} CPU s/s ({res.wall_s:.0f} s wall), "
                   f"{res.sweeps_per_step:6.0f} sweeps, {res.nonconverged_steps} at the cap, "
                   f"overlap {res.max_overlap_rel:.1e} d, front {fronts} m", err=True)

    rows = bench_column.run(sizes=[int(s) for s in sizes.split(",")],
                            aspects=[float(a) for a in aspects.split(",")],
                            variants=variants.split(","), tolerance=tolerance, theta=theta,
                            duration=duration, progress=progress)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps(rows, indent=1))
    click.echo(out)


if __name__ == "__main__":
    main()
