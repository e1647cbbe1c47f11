"""The run loop: per step, the end criteria, the hooks, the step, the recorded series, the
frames and the checkpoints; then the outputs."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from slidesim.errors import SolverDivergedError
from slidesim.io import checkpoint
from slidesim.run.checkpoints import (CHECKPOINT_NAME, _checkpoint_state, _read_checkpoint,
                                      _restore_checkpoint)
from slidesim.run.outputs import _write_diverged_outputs, _write_outputs
from slidesim.run.scene import RunResult, RunScene, RunSettings
from slidesim.run.recorder import Recorder

log = logging.getLogger("slidesim.run")

UNRELAXED_SUFFIX = "_unrelaxed"
"""Appended to the status of a run from a preparation that missed its relaxation criterion
(``run.preparation.relaxation.allow_unrelaxed: true``), e.g. ``equilibrium_unrelaxed``."""


# ------------------------------------------------------------------------------------ the loop
def run_scene(scene: RunScene, out_dir: str | Path, resume: bool = False,
              until: float | None = None, vtk: bool = True, progress: bool = True,
              figures: bool = True, extra_summary: dict | None = None,
              overwrite: bool = False) -> RunResult:
    """Run ``scene`` to its end criterion (see :data:`slidesim.report.summary_keys.
    CRITERIA_DOC`), writing into ``out_dir``.

    ``until``: stop at this time since the relaxed state (s) with status "until" and a
    checkpoint, so that ``resume=True`` continues. The folder is claimed first
    (:func:`slidesim.io.folders.claim_run_folder`): a folder holding another run is refused
    unless ``overwrite`` (which removes that run's files) or ``resume``. Raises
    :class:`SolverDivergedError` (after writing the partial outputs and summary.json, status
    "diverged") if the solver diverges, and ``KeyboardInterrupt`` on Ctrl-C after writing a
    checkpoint at the end of the current step.
    """
    from slidesim.io.folders import claim_run_folder

    with claim_run_folder(out_dir, resume=resume, overwrite=overwrite) as out:
        saved = _read_checkpoint(scene, out) if resume else None
        return _run_claimed(scene, out, saved, until, vtk, progress, figures,
                            extra_summary or {})


def _run_claimed(scene: RunScene, out: Path, saved: dict | None, until: float | None,
                 vtk: bool, progress: bool, figures: bool, extra_summary: dict) -> RunResult:
    from slidesim.interrupts import deferred_interrupt

    sim, settings = scene.sim, scene.settings
    ckpt_path = out / CHECKPOINT_NAME
    if saved is not None:
        recorder = _restore_checkpoint(scene, saved)
        t0, wall_before = saved["t0"], saved["wall_s"]
        next_frame, steps_done = saved["next_frame"], saved["steps_done"]
    else:
        recorder = Recorder(sim.disks.n, list(scene.lines))
        recorder.capture_static(sim)
        t0, wall_before, next_frame, steps_done = sim.t, 0.0, 1, 0
        sim.nonconverged_steps = 0
        recorder.record_frame(scene, 0.0, scene.output_masks())

    def t_rel() -> float:
        return sim.t - t0

    def write_checkpoint(wall_now: float) -> None:
        checkpoint.write(ckpt_path, _checkpoint_state(scene, recorder, t0, wall_now, next_frame,
                                                      steps_done), scene.identity())

    _log_settings(scene, saved is not None)
    status = None
    bar = _progress_bar(settings, t_rel(), progress)
    wall_start = time.perf_counter()
    last_update, steps_at_update = wall_start, steps_done
    error: SolverDivergedError | None = None
    stop_following = sim.on_remove_disks(recorder.remap)  # disk_id through removals (erosion)
    try:
        with deferred_interrupt() as interrupted:
            while True:
                status = _end_reason(scene, t_rel(), until, steps_done)
                if status is not None:
                    break
                for hook in scene.hooks:  # e.g. erosion: remove the disks inside its window
                    hook(sim)
                stats = sim.step()
                steps_done += 1
                masks = scene.output_masks()
                recorder.record_step(scene, stats, t_rel(), masks)
                if t_rel() >= next_frame * settings.output_interval_s - 0.5 * sim.dt:
                    recorder.record_frame(scene, t_rel(), masks)
                    next_frame += 1
                if settings.checkpoint_every and steps_done % settings.checkpoint_every == 0:
                    write_checkpoint(wall_before + time.perf_counter() - wall_start)
                if interrupted():  # Ctrl-C: stop at this step boundary, resumable
                    write_checkpoint(wall_before + time.perf_counter() - wall_start)
                    raise KeyboardInterrupt
                now = time.perf_counter()
                if bar is not None and now - last_update > 0.5:
                    rate = (steps_done - steps_at_update) / (now - last_update)
                    bar.set_postfix_str(
                        f"{rate:.0f} steps/s, KE {stats.kinetic_energy:.3g} J, sweeps "
                        f"{stats.sweeps}, v_max {stats.max_velocity:.2g} m/s, h_w "
                        f"{recorder.steps['water_level'][-1]:.1f} m", refresh=False)
                    bar.update(t_rel() - bar.n)
                    last_update, steps_at_update = now, steps_done
    except SolverDivergedError as exc:
        error, status = exc, "diverged"
    finally:
        stop_following()
        if bar is not None:
            bar.update(max(0.0, t_rel() - bar.n))
            bar.close()
    wall = wall_before + time.perf_counter() - wall_start
    log.debug("stepping: %d steps in %.1f s wall (%.0f steps/s), %d not converged, status %s",
              steps_done, wall, steps_done / wall if wall > 0 else 0.0, sim.nonconverged_steps,
              status)
    if error is None:
        write_checkpoint(wall)  # before the closing frame, so a resumed run records the same frames
    if recorder.frames["time"][-1] < t_rel() - 0.5 * sim.dt:
        recorder.record_frame(scene, t_rel(), scene.output_masks())
    if scene.preparation.get("relaxed") is False and status != "diverged":
        status += UNRELAXED_SUFFIX
    if error is None:
        return _write_outputs(scene, recorder, out, status, wall, steps_done, vtk, figures,
                              extra_summary)
    _write_diverged_outputs(scene, recorder, out, wall, steps_done, vtk, figures,
                            {**extra_summary, "error": str(error)})
    raise SolverDivergedError(f"{error} (partial outputs and summary.json in {out})") from error


def _log_settings(scene: RunScene, resumed: bool) -> None:
    sim, settings = scene.sim, scene.settings
    solver = sim.solver
    log.debug("solver: %s, dt %.3g s, theta %g, tolerance %.3g (%s), sweeps %d to %d; "
              "%d disks, %d contacts", solver.method, sim.dt, sim.theta, solver.tolerance,
              solver.measure, solver.min_sweeps, solver.max_sweeps, sim.disks.n, sim.contacts.n)
    log.debug("run: %s, until %s s, output every %g s, checkpoint every %d steps, triggers end "
              "at %g s", "resumed from the checkpoint" if resumed else "from the relaxed state",
              settings.duration_s, settings.output_interval_s, settings.checkpoint_every,
              settings.trigger_end_s)


def _end_reason(scene: RunScene, t_rel: float, until: float | None, steps_done: int) -> str | None:
    s = scene.settings
    eps = 0.5 * scene.sim.dt
    if until is not None and t_rel >= until - eps:
        return "until"
    if s.duration_s is not None and t_rel >= s.duration_s - eps:
        return "duration"
    if (s.stop_kinetic_energy_j is None and s.stop_max_velocity_m_s is None) or steps_done == 0:
        return None
    if t_rel < s.trigger_end_s - eps:
        return None
    stats = scene.sim.stats
    if stats is None:
        return None
    ok = True
    if s.stop_kinetic_energy_j is not None:
        ok &= stats.kinetic_energy < s.stop_kinetic_energy_j
    if s.stop_max_velocity_m_s is not None:
        ok &= stats.max_velocity < s.stop_max_velocity_m_s
    return "equilibrium" if ok else None


def _progress_bar(settings: RunSettings, start: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    total = settings.duration_s
    bar = tqdm(total=total, initial=start, unit="s", unit_scale=False, dynamic_ncols=True,
               desc="simulated time", bar_format="{desc}: {n:.1f}/{total_fmt} s |{bar}| "
               "[{elapsed}<{remaining}] {postfix}" if total else "{desc}: {n:.1f} s "
               "[{elapsed}] {postfix}", mininterval=0.5)
    return bar
