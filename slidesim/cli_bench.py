"""``slidesim bench``: time the engine on dense settled piles (see :mod:`slidesim.bench`)."""

from __future__ import annotations

import json
import logging

import click

from slidesim.bench_defaults import SIZES, SOLVERS
from slidesim.cli_guard import FiniteFloat, guarded

log = logging.getLogger(__name__)


def _sizes(ctx, param, value: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in value.split(",") if s.strip())
    except ValueError:
        raise click.BadParameter(f"{value!r}: give disk counts separated by commas, e.g. 1000,4000")
    if not sizes or min(sizes) < 10:
        raise click.BadParameter("give at least one size ≥ 10 disks")
    return sizes


@click.command("bench")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of tables.")
@click.option("--sizes", default=",".join(str(n) for n in SIZES), show_default=True,
              callback=_sizes, help="Pile sizes, disks, comma separated.")
@click.option("--steps", default=20, show_default=True, type=click.IntRange(1),
              help="Timed steps per size (a third at 16k, a fifth at ≥ 64k disks).")
@click.option("--tolerance", default=1e-3, show_default=True, type=FiniteFloat(min=0, min_open=True),
              help="Gauss–Seidel tolerance of the timed steps.")
@click.option("--accuracy-size", default=1000, show_default=True, type=click.IntRange(0),
              help="Disks of the accuracy sweep (tolerances 1e-2..1e-4 against 1e-6); 0 skips it.")
@click.option("--method", default="gauss_seidel", show_default=True,
              type=click.Choice(SOLVERS),
              help="Contact solver of the timed sizes (mprgp: tolerance in m/s).")
@click.option("--solvers-size", default=1000, show_default=True, type=click.IntRange(0),
              help="Disks of the solver comparison (every solver at 1e-3 and 1e-4 m/s against "
              "serial Gauss–Seidel at 1e-7 m/s); 0 skips it.")
@guarded()
def bench_command(as_json: bool, sizes, steps: int, tolerance: float, accuracy_size: int,
                  method: str, solvers_size: int) -> None:
    """Benchmark steps on dense settled piles: ms per step by phase, Gauss–Seidel throughput,
    sweeps per step, the error against the solver tolerance, and the solvers side by side."""
    from slidesim import bench

    def progress(res):
        if not as_json:
            log.info(f"  {res.n_disks:>6} disks: {res.step_ms:9.1f} ms/step "
                     f"({res.sweeps_per_step:.0f} sweeps)")

    out = bench.run_benchmarks(sizes=sizes, steps=steps, tolerance=tolerance,
                               accuracy_size=accuracy_size, progress=progress, method=method,
                               solvers_size=solvers_size)
    if as_json:
        click.echo(json.dumps(out))
        return
    click.echo(format_report(out))


def format_report(out: dict) -> str:
    """Plain-text tables of a :func:`slidesim.bench.run_benchmarks` result."""
    lines = [f"machine: {out['machine']['cpus']} CPUs, {out['machine']['platform']}",
             f"scene: d {out['scene']['d_min']}–{out['scene']['d_max']} m, μ_s {out['scene']['mu_s']}, "
             f"Δt {out['scene']['dt']} s, measure {out['scene']['measure']}", "",
             f"solver of the sizes: {out['sizes'][0]['method'] if out['sizes'] else '-'}",
             f"{'disks':>7} {'contacts':>9} {'tol':>7} {'ms/step':>9} {'detect':>8} {'solve':>9} "
             f"{'other':>7} {'sweeps':>7} {'updates/s':>10} {'nonconv':>7}"]
    for r in out["sizes"]:
        lines.append(f"{r['n_disks']:>7} {r['n_active']:>9.0f} {r['tolerance']:>7.0e} {r['step_ms']:>9.1f} "
                     f"{r['detect_ms']:>8.1f} {r['solve_ms']:>9.1f} {r['other_ms']:>7.1f} "
                     f"{r['sweeps_per_step']:>7.0f} {r['updates_per_s']:>10.3g} "
                     f"{r['nonconverged_steps']:>7d}")
    acc = out["accuracy"]
    if acc["reference"]:
        ref = acc["reference"]
        lines += ["", f"accuracy ({acc['n_disks']} disks, {acc['steps']} steps from the same "
                      f"settled state, cold start; reference tolerance {ref['tolerance']:.0e}: "
                      f"{ref['step_ms']:.1f} ms/step, {ref['sweeps_per_step']:.0f} sweeps, "
                      f"floor vs weight {ref['floor_error_weight']:.2%})",
                  f"{'tol':>7} {'ms/step':>9} {'sweeps':>7} {'floor/W err':>12} "
                  f"{'floor/ref err':>14} {'force/ref err':>14}"]
        for a in acc["tolerances"]:
            lines.append(f"{a['tolerance']:>7.0e} {a['step_ms']:>9.2f} {a['sweeps_per_step']:>7.0f} "
                         f"{a['floor_error_weight']:>12.2%} {a['floor_error_reference']:>14.2%} "
                         f"{a['force_error_reference']:>14.2%}")
    solvers = out["solvers"]
    if solvers["reference"]:
        ref = solvers["reference"]
        lines += ["", f"solvers ({solvers['n_disks']} disks, {solvers['steps']} steps from one "
                      f"settled state, velocity measure; reference serial Gauss–Seidel at "
                      f"{ref['tolerance']:.0e} m/s: {ref['step_ms']:.1f} ms/step, "
                      f"{ref['sweeps_per_step']:.0f} sweeps)",
                  f"{'solver':>31} {'tol m/s':>8} {'ms/step':>9} {'sweeps':>7} "
                  f"{'floor/W err':>12} {'force err':>10}"]
        for a in solvers["points"]:
            lines.append(f"{a['method']:>31} {a['tolerance']:>8.0e} {a['step_ms']:>9.2f} "
                         f"{a['sweeps_per_step']:>7.0f} {a['floor_error_reference']:>12.2e} "
                         f"{a['force_error_reference']:>10.1%}")
    lines.append(f"\ntotal {out['wall_s']:.0f} s")
    return "\n".join(lines)
