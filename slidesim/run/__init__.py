"""Landslide runs: preparation (cached) → triggers → simulation to a new equilibrium → outputs.

:func:`run_case` is what ``slidesim run CASE`` does; :func:`run_scene` is the same loop on any
:class:`RunScene` built in code (tests build tiny ones with the Simulation API).

The loop, per step: check the end criteria (below), step, record the per-step series, write an
output frame every ``output_interval_s``, write a checkpoint every ``checkpoint_every`` steps.
At the end: ``result.h5`` (:mod:`slidesim.io.hdf5`), ``summary.json``
(:mod:`slidesim.report.summary`), ``figures/`` (:mod:`slidesim.io.run_figures`) and ``vtk/``
(:mod:`slidesim.io.vtk`); the series and frames are kept by :mod:`slidesim.run.recorder`.

Checkpoints (``checkpoint.npz``, :mod:`slidesim.io.checkpoint`: arrays and JSON, never a
pickle, with a checksum and the identity of the case and scene) hold ``sim.state_dict()``, the
last step's statistics, the state of every load and contact modifier (their numeric
attributes and random generators, or their own ``state_dict()``), the output buffers and the
schedule's progress (next frame, time origin, wall time so far). ``--resume`` rebuilds the
scene from the preparation cache, loads the checkpoint and continues: the final state equals
that of an uninterrupted run. Ctrl-C finishes the step and writes a checkpoint first
(:mod:`slidesim.interrupts`).

The output folder is claimed before any work (:func:`slidesim.io.folders.claim_run_folder`):
writable, locked against a second run, and holding no other run unless ``overwrite``.

The package: :mod:`~slidesim.run.scene` (RunSettings, RunScene, RunResult),
:mod:`~slidesim.run.from_case` (the scene of a case, its triggers from the registry
:data:`slidesim.loads.triggers.TRIGGERS`), :mod:`~slidesim.run.loop`,
:mod:`~slidesim.run.recorder`, :mod:`~slidesim.run.checkpoints` and :mod:`~slidesim.run.outputs`;
:func:`run_case` below. What the outputs report (summary.json, the phases, the limit-equilibrium
comparison) is :mod:`slidesim.report`.
Every name is importable from ``slidesim.run``.
"""

from __future__ import annotations

from slidesim.io import checkpoint
from slidesim.run.checkpoints import (_STATE_TYPES, CHECKPOINT_NAME, _checkpoint_state,
                                      _object_state, _read_checkpoint, _restore_checkpoint,
                                      _restore_object_state, _stateful_objects)
from slidesim.run.from_case import (_prep_progress, _weakened_function, case_identity,
                                    install_triggers, relaxation_failure, scene_from_case,
                                    settings_from_case, time_step_control, trigger_end_time)
from slidesim.run.loop import (UNRELAXED_SUFFIX, _end_reason, _log_settings, _progress_bar,
                               _run_claimed, run_scene)
from slidesim.run.outputs import (RESULT_NAME, SUMMARY_NAME, _write_diverged_outputs,
                                  _write_outputs)
from slidesim.run.scene import RunResult, RunScene, RunSettings

__all__ = [
    "CHECKPOINT_NAME", "RESULT_NAME", "SUMMARY_NAME", "UNRELAXED_SUFFIX", "RunResult",
    "RunScene", "RunSettings", "case_identity", "install_triggers", "relaxation_failure",
    "run_case", "run_scene", "scene_from_case", "settings_from_case", "time_step_control",
    "trigger_end_time",
]
_PRIVATE = (_checkpoint_state, _object_state, _restore_checkpoint, _restore_object_state,
            _stateful_objects, _STATE_TYPES, _prep_progress, _weakened_function, _end_reason,
            _log_settings, _progress_bar,
            _write_diverged_outputs, _write_outputs)
"""The private helpers, re-exported where code written against the single module finds them."""


def run_case(case, out_dir, resume: bool = False, until: float | None = None, vtk: bool = True,
             progress: bool = True, cache_dir=None, checkpoint_every: int | None = None,
             overwrite: bool = False, figures: bool = True) -> RunResult:
    """``slidesim run``: prepare (cached) → triggers → simulate to equilibrium → outputs.

    ``case``: a :class:`~slidesim.case.LoadedCase` (:func:`~slidesim.case.load_case`) or a
    path to a case file. Before any work the output folder is claimed (writable, locked, no
    other run in it unless ``overwrite``) and, with ``resume``, its checkpoint is checked
    against the case. ``scene_from_case`` is looked up in this package when called (a test
    may replace it). Raises :class:`~slidesim.case.CaseError` / :class:`InputError` on bad
    input, :class:`RelaxationFailedError` when the preparation does not relax (unless the case
    allows it) and :class:`SolverDivergedError` when the solver diverges. ``figures=False``
    skips the PNG figures (``slidesim ensemble --no-figures``).
    """
    from slidesim.case import LoadedCase, case_cache_key, load_case
    from slidesim.io.folders import claim_run_folder

    loaded = case if isinstance(case, LoadedCase) else load_case(case)
    with claim_run_folder(out_dir, resume=resume, overwrite=overwrite) as out:
        identity = case_identity(loaded.case)
        expected = {"scene": f"{case_cache_key(loaded, 'relaxed')}:{identity}",
                    "case": identity}
        # refuse a missing or foreign checkpoint before preparing
        early = checkpoint.read(out / CHECKPOINT_NAME, expected) if resume else None
        scene = scene_from_case(loaded, cache_dir=cache_dir, progress=progress,
                                checkpoint_every=checkpoint_every)
        saved = None
        if resume:
            saved = _read_checkpoint(scene, out, early if scene.identity() == expected else None)
        return _run_claimed(scene, out, saved, until, vtk, progress, figures, {})
