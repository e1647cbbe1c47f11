"""``slidesim prepare CASE [--out DIR] [--json]``: the relaxed, bonded slope of a case (cached).

Exit codes (:mod:`slidesim.cli_guard`): 0 relaxed; 1 the solver diverged; 2 bad input (the
case, or a cache or --out folder that cannot be written); 3 the relaxation did not reach its
criterion (named; the scene is still cached and its figures written, so the numbers can be
inspected).
"""

from __future__ import annotations

import json
import logging
import time
import warnings
from pathlib import Path

import click

from slidesim.case import CaseError, load_case
from slidesim.cli_guard import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_NOT_RELAXED, guarded
from slidesim.errors import SolverDivergedError

log = logging.getLogger(__name__)


def _progress_logger():
    """The preparation's stages as INFO log lines on stderr (hidden by -q)."""
    last = {"t": 0.0}

    def progress(stage: str, info: dict) -> None:
        now = time.perf_counter()
        if stage == "relax":
            if now - last["t"] < 2.0:
                return
            last["t"] = now
            log.info(f"  {info['stage']:<11} t = {info['t']:7.3f} s  step {info['steps']:6d}  "
                     f"KE = {info['kinetic_energy']:.3g} J ({info['ke_ratio']:.2g} of peak)  "
                     f"max v = {info['max_velocity']:.3g} m/s  sweeps {info['sweeps']:3d}  "
                     f"still {info['quiet_s']:.2f} s  [{info['wall_s']:.0f} s]")
        elif stage == "deposit":
            log.info("  depositing ...")
        elif stage == "build":
            log.info(f"  {info['n_disks']} disks deposited; relaxing under gravity")
        elif stage == "bonds":
            log.info(f"  {info['n_bonds']} bonds created: " + ", ".join(
                f"{k} {v}" for k, v in info["by_kind"].items()))
        elif stage == "cache" and info.get("waiting"):
            log.info(f"  waiting for another preparation of this scene ({info['path']})")
        elif stage == "cache":
            log.info(f"  {'loaded from' if info['hit'] else 'cached in'} {info['path']}")

    return progress


@click.command("prepare")
@click.argument("case", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Write the figures (section.png, relaxed.png, relaxed_detail.png) and "
                   "preparation.json here.")
@click.option("--cache-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Cache folder (default: <case dir>/.slidesim-cache).")
@click.option("--no-cache", is_flag=True, help="Neither read nor write the cache.")
@click.option("--no-equilibrate", is_flag=True,
              help="Cement right after settling; skip the bonded relaxation stage.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
@click.pass_context
@guarded()
def prepare_command(ctx: click.Context, case: Path, out_dir: Path | None, cache_dir: Path | None,
                    no_cache: bool, no_equilibrate: bool, as_json: bool) -> None:
    """Deposit, relax under gravity and cement the slope of CASE (or load it from the cache).

    Prints the relaxation report (time, steps, kinetic energy, max velocity, solid fraction,
    coordination number), the bonds and the timings.
    """
    from slidesim.scene.prepare import prepare
    from slidesim.scene.relax import RelaxationWarning

    try:
        loaded = load_case(case)
    except CaseError as exc:
        if as_json:
            click.echo(json.dumps({"ok": False, "case": str(case), "errors": exc.as_dicts()},
                                  ensure_ascii=False))
        else:
            click.echo(str(exc), err=True)
        ctx.exit(EXIT_BAD_INPUT)
        return
    from slidesim.io.atomic import write_text
    from slidesim.io.folders import require_writable

    if out_dir is not None:  # before any work
        require_writable(out_dir, "the figures folder (--out)",
                         "choose a writable folder with --out, or fix its permissions")
    progress = None if as_json else _progress_logger()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RelaxationWarning)  # reported below, loudly
            scene = prepare(loaded, cache_dir=cache_dir, progress=progress, out_dir=out_dir,
                            use_cache=not no_cache, equilibrate=not no_equilibrate)
    except SolverDivergedError as exc:
        if as_json:
            click.echo(json.dumps({"ok": False, "case": str(case), "error": str(exc)}))
        else:
            click.echo(f"error: {exc}", err=True)
        ctx.exit(EXIT_FAILED)
        return
    summary = {"ok": scene.relaxation.reached, "case": str(case), **scene.summary()}
    if not scene.relaxation.reached:
        from slidesim.run import relaxation_failure

        summary["error"] = relaxation_failure(scene.relaxation)
        summary["exit_code"] = EXIT_NOT_RELAXED
    if out_dir is not None:
        write_text(Path(out_dir) / "preparation.json", json.dumps(summary, indent=1))
    if as_json:
        click.echo(json.dumps(summary, ensure_ascii=False))
    else:
        rel = scene.relaxation
        click.echo(f"{case}: {scene.sim.disks.n} disks"
                   f"{' (from cache)' if scene.from_cache else ''}")
        click.echo(f"  settle (no bonds):   {rel.settle.summary()}")
        if rel.equilibrate is not None:
            click.echo(f"  equilibrate (bonds): {rel.equilibrate.summary()}")
        click.echo("  bonds (created → intact): " + ", ".join(
            f"{k} {rel.bonds_created_by_kind.get(k, v)} → {v}" for k, v in scene.bonds.items()))
        click.echo("  timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in scene.timings.items()))
        if scene.cache_path is not None:
            click.echo(f"  cache: {scene.cache_path}")
        for path in scene.figures:
            click.echo(f"  figure: {path}")
        if not rel.reached:
            click.echo(f"NOT RELAXED: {summary['error']}", err=True)
    if not scene.relaxation.reached:
        ctx.exit(EXIT_NOT_RELAXED)
