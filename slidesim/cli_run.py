"""``slidesim run`` and ``slidesim export-vtk``: parse, call :mod:`slidesim.run`, print.

Exit codes (:mod:`slidesim.cli_guard`): 0 success, 1 the run failed (the solver diverged; the
message says where and what to change, summary.json has status "diverged"), 2 bad input
(invalid case; missing, damaged or foreign checkpoint for --resume; an --out that cannot be
written, is in use by another run or holds a run without --overwrite; not a result file, or a
corrupted one), 3 the slope did not relax (its preparation missed a criterion, named), 130
interrupted (with the --resume command when a checkpoint was written).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from slidesim.cli_guard import EXIT_BAD_INPUT, FiniteFloat, emit_error, guarded
from slidesim.cli_logging import shows_progress


def _resume_hint(kwargs) -> str:
    from slidesim.run import CHECKPOINT_NAME

    case, out = kwargs.get("case"), kwargs.get("out") or _default_out(kwargs.get("case"))
    if not (Path(out) / CHECKPOINT_NAME).is_file():
        return "no checkpoint was written yet: run the case again to start"
    return (f"continue from the last checkpoint with: slidesim run {case} --out {out} --resume")


def _default_out(case: Path) -> Path:
    """runs/<case folder>-<case name>: every case file of a folder (quick, full...) its own."""
    folder = case.resolve().parent.name
    return Path("runs") / (f"{folder}-{case.stem}" if folder else case.stem)


def _print_summary(s: dict, out: Path) -> None:
    def fmt(v, unit="", spec=".3g"):
        return "—" if v is None else f"{v:{spec}}{unit}"

    click.echo(f"run {s.get('status')}: {s.get('n_disks')} disks, {s.get('n_steps')} steps, "
               f"{fmt(s.get('sim_time_s'), ' s', '.1f')} simulated in "
               f"{fmt(s.get('wall_time_s'), ' s', '.0f')} "
               f"(preparation {fmt(s.get('wall_time_preparation_s'), ' s', '.0f')}"
               f"{', from cache' if s.get('prepared_from_cache') else ''})")
    le = s.get("limit_equilibrium") or {}
    click.echo(f"  critical water height: DEM {fmt(s.get('critical_water_height_m'), ' m', '.1f')}"
               f"; limit equilibrium {_le_text(s, le, fmt)}")
    eb = s.get("energy_balance") or {}
    if eb:
        click.echo(f"  energy: gravity released {fmt(eb.get('gravity_work_j'), ' J')}, dissipated "
                   f"{fmt(eb.get('dissipated_j'), ' J')}, created by the solver "
                   f"{fmt(eb.get('created_fraction') and 100 * eb['created_fraction'], ' %', '.2g')}"
                   f" of it; closure {fmt(eb.get('closure_relative'), '', '.1e')}")
    vmax = s.get("max_velocity_mps")
    click.echo(f"  peak speed {fmt(vmax, ' m/s', '.1f')} "
               f"({fmt(None if vmax is None else 3.6 * vmax, ' km/h', '.0f')}); runout: front "
               f"{fmt(s.get('runout_front_m'), ' m', '.0f')}, centre of mass "
               f"{fmt(s.get('runout_com_m'), ' m', '.0f')}")
    click.echo(f"  max overlap {fmt(s.get('max_overlap_m'), ' m')}, non-converged steps "
               f"{s.get('nonconverged_steps')}, mean sweeps {fmt(s.get('mean_sweeps'), '', '.1f')}")
    sp = s.get("static_phase") or {}
    if sp.get("ratio_dT_over_mu_dN") is not None or sp.get("ratio_dBF_over_minus_dT") is not None:
        click.echo(f"  static phase: ΔT_SR/(μ ΔN'_SR) = {fmt(sp.get('ratio_dT_over_mu_dN'))}, "
                   f"ΔBF·dip/(−ΔT_SR) = {fmt(sp.get('ratio_dBF_over_minus_dT'))}")
    if "mobilisation_start" in sp:
        click.echo(f"  SR friction used T/(μN') = {fmt(sp.get('mobilisation_start'))} at the start; "
                   f"at the limit from h_w = {fmt(sp.get('mobilised_from_water_level_m'), ' m', '.1f')}, "
                   f"then dT/dN'/μ = {fmt(sp.get('ratio_slope_dT_dN_over_mu_mobilised'))}")
    click.echo(f"  result: {out / 'result.h5'}; summary: {out / 'summary.json'}")
    click.echo(f"  figures: {out / 'figures'}" + (f"; VTK: {s['vtk']}" if s.get("vtk") else ""))


def _le_text(s: dict, le: dict, fmt) -> str:
    """The limit-equilibrium estimates, each with the toe capacity it assumes, and why a
    near-zero one is near zero (docs/loads.md, "Limit equilibrium")."""
    h_model = s.get("critical_water_height_le_m")
    model_toe = le.get("toe_capacity_model_n")
    text = f"{fmt(h_model, ' m', '.1f')}"
    if model_toe:
        text += f" with the model's toe ({model_toe / 1e6:.0f} MN)"
        if h_model is not None and h_model < 0.5:
            text += ", which barely holds the dry slab"
    if le.get("toe_capacity_dem_n"):
        text += (f", {fmt(le.get('critical_water_height_dem_toe_m'), ' m', '.1f')} with the "
                 f"DEM's measured toe ({le['toe_capacity_dem_n'] / 1e6:.0f} MN)")
    if le.get("error"):
        text += f" (not computed: {le['error']})"
    if h_model is None and s.get("limit_equilibrium_error"):
        text += f" ({s['limit_equilibrium_error']})"
    return text


@click.command("run")
@click.argument("case", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (default runs/<case folder>-<case name>).")
@click.option("--resume", is_flag=True, help="Continue from DIR/checkpoint.npz.")
@click.option("--overwrite", is_flag=True,
              help="Replace the run already in --out (its result, summary, checkpoint, figures "
                   "and VTK series are removed first; other files stay).")
@click.option("--until", "until", type=FiniteFloat(min=0, min_open=True), default=None,
              help="Stop at this time since the relaxed state (s), with a checkpoint.")
@click.option("--vtk/--no-vtk", default=True, show_default=True, help="Write the VTK series.")
@click.option("--json", "as_json", is_flag=True, help="Print summary.json instead of text.")
@click.option("--cache-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Cache of relaxed scenes (default <case dir>/.slidesim-cache).")
@click.option("--no-progress", is_flag=True, help="No progress bar (-q hides it too).")
@click.pass_context
@guarded(_resume_hint)
def run_command(ctx, case: Path, out: Path | None, resume: bool, overwrite: bool,
                until: float | None, vtk: bool, as_json: bool, cache_dir: Path | None,
                no_progress: bool) -> None:
    """Run CASE: build (or load the cached) relaxed slope, apply the triggers, simulate to a new
    equilibrium; write result.h5, summary.json, figures/ and vtk/ into --out.

    The run stops at equilibrium (run.stop, checked once every trigger has finished) or at
    run.duration_s; a checkpoint is written every 10 s of simulated time, and --resume after an
    interruption gives the same result as an uninterrupted run (Ctrl-C writes one at the end
    of the current step). An --out that holds another run is refused unless --overwrite; two
    runs cannot share an --out (the second stops at once).
    """
    from slidesim.case import load_case
    from slidesim.run import run_case

    loaded = load_case(case)
    out = out or _default_out(case)
    result = run_case(loaded, out, resume=resume, until=until, vtk=vtk,
                      progress=not no_progress and not as_json and shows_progress(),
                      cache_dir=cache_dir,
                      overwrite=overwrite)
    if as_json:
        click.echo(json.dumps(result.summary, ensure_ascii=False))
    else:
        _print_summary(result.summary, out)


@click.command("export-vtk")
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
@click.option("--every", type=click.IntRange(min=1), default=1, show_default=True, help="Every k-th frame.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.pass_context
@guarded()
def export_vtk_command(ctx, result: Path, directory: Path, every: int, as_json: bool) -> None:
    """Write a ParaView series (DIRECTORY/result.pvd, one .vtu per frame, section.vtu) from
    RESULT.h5."""
    from slidesim.io.paraview_script import SCRIPT_NAME
    from slidesim.io.vtk import export_vtk_series

    if not result.is_file():
        emit_error(as_json, f"bad input: no file {result} (give the result.h5 of `slidesim run`)",
                   EXIT_BAD_INPUT)
    try:
        written = export_vtk_series(result, directory, every=every)
    except (OSError, ValueError, KeyError) as exc:
        emit_error(as_json, f"bad input: {result}: {exc}", EXIT_BAD_INPUT)
    script = Path(directory) / SCRIPT_NAME
    if as_json:
        click.echo(json.dumps({"ok": True, "pvd": str(written.pvd), "frames": written.frames,
                               "files": len(written.files), "script": str(script)}))
    else:
        click.echo(f"wrote {written.frames} frames of disks, contacts, bond breaks and water "
                   f"table ({len(written.files)} files) into {directory}; open them in "
                   f"ParaView with: pvpython {script} (or File > Open {written.pvd.name})")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_command())
