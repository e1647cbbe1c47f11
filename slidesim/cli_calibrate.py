"""Click commands ``slidesim sweep`` and ``slidesim calibrate``: parse, call
:mod:`slidesim.calibration`, print.

Registered in :mod:`slidesim.cli` as ``main.add_command(sweep_command)`` and
``main.add_command(calibrate_command)``. Exit codes: 0 success, 1 the run failed (a point failed,
the cluster failed), 2 bad input (spec, table).
"""

from __future__ import annotations

import json
import logging
import sys
import warnings

import click

from slidesim.cli_guard import (EXIT_FAILED, EXIT_OK, FiniteFloat, cluster_options, emit_error,
                                 guarded)
from slidesim.errors import InputError

log = logging.getLogger(__name__)


def _bad_input(message: str) -> None:
    raise InputError(message)  # the guard prints it (JSON under --json) and exits 2


@click.command("sweep")
@click.argument("spec_path", metavar="SPEC", type=click.Path(dir_okay=False))
@click.option("--out", "out_path", type=click.Path(dir_okay=False), required=True,
              help="table file (JSON); created, or extended with the points it lacks")
@cluster_options("point")
@click.option("--retry-failed", is_flag=True, help="rerun the points stored as failed")
@click.option("--json", "as_json", is_flag=True, help="print the report as one JSON object")
@guarded()
def sweep_command(spec_path, out_path, scheduler, n_workers, retry_failed, as_json):
    """Build or extend a calibration table (μ_s, μ_r, σ_a) → (φ*_P, φ*_R, c, ψ, A*): one biaxial
    series per grid point on Dask; resumable (points already in the table are skipped)."""
    from slidesim.calibration import SpecError, load_spec, load_table, pending_points, run_sweep
    from slidesim.labtests.protocols import RESIDUAL_STRAIN

    try:
        spec = load_spec(spec_path)
        todo = pending_points(spec, load_table(out_path), retry_failed)
    except SpecError as exc:
        _bad_input(str(exc))
    if not as_json:
        log.info(f"{len(spec.points())} points in {spec_path}, {len(todo)} to compute "
                 f"({len(spec.points()) - len(todo)} already in {out_path})")

    def progress(row, done, total):
        if as_json:
            return
        where = f"μ_s = {row['mu_s']:g}, μ_r = {row['mu_r']:g}, σ_a = {row['sigma_a_pa']:g} N/m"
        if "failed" in row:
            log.warning(f"[{done}/{total}] {where}: FAILED {row['failed']}")
        else:
            residual = (f"φ*_R = {row['phi_res_deg']:.1f}°, "
                        if row["protocol"]["strain_max"] >= RESIDUAL_STRAIN else "")
            log.info(f"  [{done}/{total}] {where}: φ*_P = {row['phi_peak_deg']:.1f}°, c = "
                     f"{row['cohesion_pa'] / 1e3:.1f} kN/m, {residual}"
                     f"{row['cpu_time_s']:.0f} s of CPU")

    try:
        report = run_sweep(spec, out_path, scheduler=scheduler, n_workers=n_workers,
                           retry_failed=retry_failed, progress=progress,
                           description=f"slidesim sweep {spec_path}")
    except SpecError as exc:
        _bad_input(str(exc))
    except Exception as exc:  # noqa: BLE001 — the cluster or a worker failed: exit 1
        emit_error(as_json, f"the sweep failed: {type(exc).__name__}: {exc}", EXIT_FAILED)
    if as_json:
        click.echo(json.dumps(report.as_dict()))
    else:
        click.echo(f"{report.computed} computed, {report.skipped} skipped, {report.failed} failed "
                   f"on {report.scheduler} in {report.wall_time_s:.0f} s; table {out_path}")
    sys.exit(EXIT_FAILED if report.failed else EXIT_OK)


def _fmt(q: str, v) -> str:
    if v is None:
        return "—"
    return f"{v / 1e3:.1f} kN/m" if q.endswith("_pa") else f"{v:.2f}°"


@click.command("calibrate")
@click.option("--phi-peak", "phi_peak", type=FiniteFloat(min=0, max=90, min_open=True, max_open=True),
              required=True, metavar="DEG", help="target peak friction angle φ*_P, degrees")
@click.option("--cohesion", type=FiniteFloat(min=0), required=True, metavar="PA",
              help="target peak cohesion c, N/m (Pa per metre of thickness)")
@click.option("--phi-res", "phi_res", type=FiniteFloat(min=0, max=90, min_open=True, max_open=True),
              default=None, metavar="DEG", help="target residual friction angle φ*_R, degrees")
@click.option("--table", "table_path", type=click.Path(dir_okay=False), default=None,
              help="calibration table (default: the table installed with the package, slidesim/data/calibration_table_small.json)")
@click.option("--nearest", type=click.IntRange(min=1), default=3, show_default=True,
              help="measured points to list")
@click.option("--json", "as_json", is_flag=True, help="print the result as one JSON object")
@guarded()
def calibrate_command(phi_peak, cohesion, phi_res, table_path, nearest, as_json):
    """Inverse calibration: the contact parameters (μ_s, μ_r, σ_a) whose interpolated
    (φ*_P, c [, φ*_R]) match a target rock, with the nearest measured table points."""
    from pathlib import Path

    from slidesim.calibration import (DEFAULT_TABLE, CalibrationWarning, SpecError, calibrate,
                                      load_table)

    path = Path(table_path) if table_path else DEFAULT_TABLE
    if not path.exists():
        _bad_input(f"no calibration table at {path} (give --table, or build one with "
                   "`slidesim sweep SPEC --out TABLE`)")
    try:
        table = load_table(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CalibrationWarning)  # printed below
            result = calibrate(table, phi_peak, cohesion, phi_res, n_nearest=nearest)
    except SpecError as exc:
        _bad_input(str(exc))
    if as_json:
        d = result.as_dict()
        d["table"] = str(path)
        click.echo(json.dumps(d))
        return
    for m in result.warnings:
        log.warning(m)
    p = result.parameters
    click.echo(f"table: {path} ({len(table['points'])} points)")
    proto = result.protocol.get("protocol") or {}
    if proto:
        pressures = ", ".join(f"{v / 1e6:g}" for v in result.protocol["pressures_pa"])
        click.echo(f"protocol: {proto['n_disks']} disks, seeds {proto['seeds']}, tolerance "
                   f"{proto['tolerance']:g}, pressures {pressures} MN/m "
                   f"({result.protocol['n_points']} points used)")
    click.echo(f"chosen: μ_s = {p['mu_s']:.3f}, μ_r = {p['mu_r']:.3f}, "
               f"σ_a = {p['sigma_a_pa'] / 1e3:.1f} kN/m")
    click.echo("quantity        target      predicted   range in table")
    for q in ("phi_peak_deg", "cohesion_pa", "phi_res_deg", "adhesion_pa"):
        rng = result.ranges.get(q)
        click.echo(f"  {q:<13} {_fmt(q, result.target.get(q)):>11} "
                   f"{_fmt(q, result.predicted.get(q)):>11}   "
                   + (f"[{_fmt(q, rng[0])}, {_fmt(q, rng[1])}]" if rng else ""))
    click.echo(f"misfit {result.misfit:.2f} (≤ 1: matched within 1° and "
               f"{result.tolerances['cohesion_pa'] / 1e3:.1f} kN/m): "
               f"{'matched' if result.matched else 'NOT matched'}")
    rel = result.relation
    if rel.get("sigma_a_pa"):
        click.echo(f"relation: σ_a = c / (β tan φ*_P) = {rel['sigma_a_pa'] / 1e3:.1f} kN/m with "
                   f"β = {rel['beta']:.3g} ({rel['beta_source']})")
    click.echo("nearest measured points (misfit to the target; parameter distance to the choice,"
               " box-scaled):")
    for r in result.nearest:
        click.echo(f"  μ_s = {r['mu_s']:g}, μ_r = {r['mu_r']:g}, σ_a = {r['sigma_a_pa'] / 1e3:g} "
                   f"kN/m: φ*_P = {r['phi_peak_deg']:.1f}°, c = {r['cohesion_pa'] / 1e3:.1f} kN/m,"
                   f" φ*_R = {r['phi_res_deg']:.1f}°; misfit {r['target_misfit']:.2f}, "
                   f"distance {r['parameter_distance']:.2f}")
