"""Click command ``slidesim ensemble``: parse, call :mod:`slidesim.ensemble`, print.

Registered in :mod:`slidesim.cli`. Exit codes: 0 every member finished, 1 a member failed or
diverged (the others and the tables are written), 2 bad input (the case, a ``--vary`` key or
value, a member's case, an ``--out`` holding another ensemble), 130 interrupted (rerun the same
command to continue).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from slidesim.cli_guard import EXIT_FAILED, EXIT_OK, cluster_options, guarded


def _continue_hint(kwargs) -> str:
    return ("finished members are kept: rerun the same command to continue "
            f"(--out {kwargs.get('out')})")


def _outcome_text(outcome: dict, summary: dict | None) -> str:
    if "error" in outcome:
        return f"FAILED {outcome['error']}"
    s = summary or {}

    def fmt(key, unit, spec=".3g"):
        value = s.get(key)
        return "—" if value is None else f"{value:{spec}} {unit}"

    return (f"{outcome.get('status')}, h_c {fmt('critical_water_height_m', 'm')}, v_max "
            f"{fmt('max_velocity_mps', 'm/s')}, front {fmt('runout_front_m', 'm')}, "
            f"{fmt('wall_time_s', 's', '.1f')}")


@click.command("ensemble")
@click.argument("case", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--vary", "vary", multiple=True, metavar="KEY=V1,V2,...",
              help="a dotted case key and its values (repeatable; the members are the "
                   "Cartesian product), e.g. solver.dt_s=5e-3,2.5e-3")
@click.option("--seeds", "n_seeds", type=int, default=1, show_default=True,
              help="seeds per combination: run.seed + k and the deposition seed + k, "
                   "k = 0..N-1")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="ensemble folder: ensemble.json, members/<id>/, the tables")
@cluster_options("member")
@click.option("--vtk/--no-vtk", default=False, show_default=True,
              help="keep each member's VTK series")
@click.option("--figures/--no-figures", default=True, show_default=True,
              help="each member's figures")
@click.option("--cache-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="cache of relaxed scenes (default <case dir>/.slidesim-cache)")
@click.option("--json", "as_json", is_flag=True, help="print the report as one JSON object")
@guarded(_continue_hint)
def ensemble_command(case, vary, n_seeds, out, scheduler, n_workers, vtk, figures, cache_dir,
                     as_json):
    """Run variants of CASE (every combination of the --vary values × --seeds seeds) on Dask;
    resumable (finished members are kept); ensemble.csv holds one row per member, and
    ensemble_summary.csv/.json the mean, standard deviation and 95 % interval of the mean of
    each figure per combination (docs/ensembles.md)."""
    from slidesim.ensemble import MEMBERS_DIR, read_summary, run_ensemble
    from slidesim.ensemble_spec import build_ensemble
    from slidesim.ensemble_table import summary_text

    ensemble = build_ensemble(case, list(vary), n_seeds)
    if not as_json:
        n_combos = len({m.combination for m in ensemble.members})
        click.echo(f"{len(ensemble.members)} members ({n_combos} combination(s) × {n_seeds} "
                   f"seed(s)) of {case} into {out}", err=True)

    def progress(member, outcome, done, total):
        if not as_json:
            summary = read_summary(Path(out) / MEMBERS_DIR / member.id)
            click.echo(f"  [{done}/{total}] {member.id} ({member.label()}): "
                       f"{_outcome_text(outcome, summary)}", err=True)

    report = run_ensemble(ensemble, out, scheduler=scheduler, n_workers=n_workers, vtk=vtk,
                          figures=figures, cache_dir=cache_dir, progress=progress)
    if as_json:
        click.echo(json.dumps(report.as_dict(), allow_nan=False, default=str))
    else:
        click.echo(summary_text(report.combinations))
        click.echo(f"{report.computed} computed, {report.skipped} skipped, {report.failed} "
                   f"failed on {report.scheduler} in {report.wall_time_s:.0f} s; table "
                   f"{report.table}, summary {Path(out) / 'ensemble_summary.csv'}")
    sys.exit(EXIT_FAILED if report.failed else EXIT_OK)
