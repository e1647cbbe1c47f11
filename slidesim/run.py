"""Landslide runs: preparation (cached) → triggers → simulation to a new equilibrium → outputs.

:func:`run_case` is what ``slidesim run CASE`` does; :func:`run_scene` is the same loop on any
:class:`RunScene` built in code (tests build tiny ones with the Simulation API).

The loop, per step: check the end criteria (below), step, record the per-step series, write an
output frame every ``output_interval_s``, write a checkpoint every ``checkpoint_every`` steps.
At the end: ``result.h5`` (:mod:`slidesim.io.hdf5`), ``summary.json``
(:mod:`slidesim.run_summary`), ``figures/`` (:mod:`slidesim.io.run_figures`) and ``vtk/``
(:mod:`slidesim.io.vtk`); the series and frames are kept by :mod:`slidesim.run_recorder`.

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
"""

from __future__ import annotations

import copy
import json
import logging
import math
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from slidesim import __version__
from slidesim.case import canonical_sha256
from slidesim.errors import InputError, RelaxationFailedError, SolverDivergedError
from slidesim.io import checkpoint
from slidesim.io.atomic import write_text
from slidesim.io.finite_json import finite
from slidesim.run_recorder import Recorder
from slidesim.run_summary import (  # noqa: F401  (re-exported: tests, docs)
    CRITERIA_DOC,
    DESTABILISATION_SPEED_M_S,
    FAILURE_SPEED_M_S,
    MOBILISED,
    PROPAGATION_SPEED_M_S,
    SMOOTHING_S,
    SUMMARY_KEYS,
    _solid_fraction,
    build_summary,
    energy_balance,
    phase_times,
    static_phase_check,
)

log = logging.getLogger(__name__)

CHECKPOINT_NAME = checkpoint.NAME
RESULT_NAME = "result.h5"
SUMMARY_NAME = "summary.json"
UNRELAXED_SUFFIX = "_unrelaxed"
"""Appended to the status of a run from a preparation that missed its relaxation criterion
(``run.preparation.relaxation.allow_unrelaxed: true``), e.g. ``equilibrium_unrelaxed``."""


# ------------------------------------------------------------------------------------ scene
@dataclass
class RunSettings:
    """When to write and when to stop (from the case's ``run`` section)."""

    duration_s: float | None = None
    stop_kinetic_energy_j: float | None = None
    stop_max_velocity_m_s: float | None = None
    output_interval_s: float = 1.0
    trigger_end_s: float = 0.0
    checkpoint_every: int = 2000

    def __post_init__(self):
        if self.duration_s is None and self.stop_kinetic_energy_j is None \
                and self.stop_max_velocity_m_s is None:
            raise InputError("run: no end (give run.duration_s and/or run.stop)")


@dataclass
class RunScene:
    """A prepared simulation and what the outputs need to describe it.

    sim: the relaxed, bonded Simulation with its loads (the triggers) installed and its reference
    marked; water: the water-table load or None (needs ``level(t)``, ``active(sim)``);
    pore_pressure: ``(sim, name) → U`` N, the pore-pressure resultant on a line, or None (0);
    the effective normal and tangential resultants are the contact resultants
    (``sim.line_resultant``); weakened: ``sim → (n,) bool`` or
    None; lines: name → (role, (k, 2) points); domain_names: names of the disk groups in order.
    """

    sim: Any
    settings: RunSettings
    lines: dict[str, tuple[str, np.ndarray]]
    domain_names: list[str]
    water: Any = None
    pore_pressure: Callable | None = None
    weakened: Callable | None = None
    case_text: str = ""
    case_path: str = ""
    le_critical_height_m: float | None = None
    le_inputs: tuple | None = None    # (SlabGeometry, Strengths, DEM solid fraction)
    hooks: list = field(default_factory=list)
    line_friction: dict[str, float] = field(default_factory=dict)
    preparation: dict[str, Any] = field(default_factory=dict)
    rebuild_id: str = ""
    case_identity: str = ""

    def identity(self) -> dict[str, str]:
        """What a checkpoint of this scene must match to be resumed: the prepared scene
        (``rebuild_id``) and the case's content (:func:`case_identity`)."""
        return {"scene": self.rebuild_id, "case": self.case_identity}

    def water_level(self) -> float:
        """Height of the water table now, m (0 without one)."""
        if self.water is None:
            return 0.0
        return float(max(0.0, self.water.level(self.sim.t)))


@dataclass
class RunResult:
    """What a run produced: paths, the summary dict and how it ended."""

    out_dir: Path
    result_path: Path
    summary: dict
    status: str
    figures: list[Path] = field(default_factory=list)
    vtk_path: Path | None = None


# ------------------------------------------------------------------------------------ loads state
_STATE_TYPES = (np.ndarray, int, float, bool, np.generic, np.random.Generator)
"""Attributes of a load, contact modifier or hook that a checkpoint keeps (numbers, arrays,
random generators); the rest is rebuilt from the case."""


def _object_state(obj) -> dict:
    """State of a load / contact modifier / hook (its own ``state_dict()`` when it has one)."""
    if hasattr(obj, "state_dict") and callable(obj.state_dict):
        return {"state_dict": copy.deepcopy(obj.state_dict())}
    attrs = getattr(obj, "__dict__", {})
    return {"attributes": {k: copy.deepcopy(v) for k, v in attrs.items()
                           if isinstance(v, _STATE_TYPES)}}


def _restore_object_state(obj, state: dict) -> None:
    if "state_dict" in state:
        obj.load_state_dict(copy.deepcopy(state["state_dict"]))
        return
    for k, v in state["attributes"].items():
        setattr(obj, k, copy.deepcopy(v))


def _stateful_objects(scene: RunScene) -> list:
    """Loads and contact modifiers, whose state a checkpoint keeps. Hooks (erosion) hold none
    that the dynamics depend on: they act by the clock."""
    return list(scene.sim.loads) + list(scene.sim.contact_modifiers)


def _masks(scene: RunScene):
    sim = scene.sim
    n = sim.disks.n
    # "submerged" in the outputs: below the table *and* carrying buoyancy (not switched off
    # past D_c), as the output registry says
    submerged = (np.asarray(scene.water.active(sim), bool) if scene.water is not None
                 else np.zeros(n, bool))
    weakened = (np.asarray(scene.weakened(sim), bool) if scene.weakened is not None
                else np.zeros(n, bool))
    return submerged, weakened


# ------------------------------------------------------------------------------------ the loop
def run_scene(scene: RunScene, out_dir: str | Path, resume: bool = False,
              until: float | None = None, vtk: bool = True, progress: bool = True,
              figures: bool = True, extra_summary: dict | None = None,
              overwrite: bool = False) -> RunResult:
    """Run ``scene`` to its end criterion (see :data:`CRITERIA_DOC`), writing into ``out_dir``.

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


def _read_checkpoint(scene: RunScene, out: Path, state: dict | None = None) -> dict:
    """The checkpoint in ``out`` (or its ``state`` read already), checked against ``scene``
    (InputError otherwise)."""
    path = out / CHECKPOINT_NAME
    if state is None:
        state = checkpoint.read(path, scene.identity())
    sim = scene.sim
    fix = "resume with the case that wrote it, or " + checkpoint.FRESH_START
    try:
        saved_sim, objects = state["sim"], state["objects"]
        mine = sim.state_dict()
        ok = set(saved_sim) == set(mine) and all(
            np.asarray(saved_sim[k]).dtype == v.dtype for k, v in mine.items())
        ok &= len(objects) == len(_stateful_objects(scene))
        ok &= all(key in state for key in ("recorder", "t0", "wall_s", "next_frame",
                                           "steps_done", "nonconverged_steps", "stats"))
    except (KeyError, TypeError, AttributeError):
        ok = False
    if not ok:
        raise InputError(f"checkpoint {path} does not fit this scene (other state arrays, loads "
                         f"or triggers); {fix}")
    return state


def _checkpoint_state(scene: RunScene, recorder: "Recorder", t0: float, wall_s: float,
                      next_frame: int, steps_done: int) -> dict:
    sim = scene.sim
    return {"sim": sim.state_dict(),
            "objects": [_object_state(o) for o in _stateful_objects(scene)],
            "recorder": recorder.state(), "t0": t0, "wall_s": wall_s,
            "next_frame": next_frame, "steps_done": steps_done,
            "nonconverged_steps": sim.nonconverged_steps,
            "stats": None if sim.stats is None else asdict(sim.stats)}


def _restore_checkpoint(scene: RunScene, state: dict) -> "Recorder":
    from slidesim.simulation import StepStats

    sim = scene.sim
    sim.load_state_dict(state["sim"])
    for obj, st in zip(_stateful_objects(scene), state["objects"]):
        _restore_object_state(obj, st)
    sim.nonconverged_steps = state["nonconverged_steps"]
    sim.stats = None if state["stats"] is None else StepStats(**state["stats"])
    return Recorder.from_state(state["recorder"])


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
        submerged, weakened = _masks(scene)
        recorder.record_frame(scene, 0.0, submerged, weakened)

    def t_rel() -> float:
        return sim.t - t0

    def write_checkpoint(wall_now: float) -> None:
        checkpoint.write(ckpt_path, _checkpoint_state(scene, recorder, t0, wall_now, next_frame,
                                                      steps_done), scene.identity())

    _install_removal_tracking(sim, recorder)
    _log_settings(scene, saved is not None)
    status = None
    bar = _progress_bar(settings, t_rel(), progress)
    wall_start = time.perf_counter()
    last_update, steps_at_update = wall_start, steps_done
    error: SolverDivergedError | None = None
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
                submerged, weakened = _masks(scene)
                recorder.record_step(scene, stats, t_rel(), submerged, weakened)
                if t_rel() >= next_frame * settings.output_interval_s - 0.5 * sim.dt:
                    recorder.record_frame(scene, t_rel(), submerged, weakened)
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
        submerged, weakened = _masks(scene)
        recorder.record_frame(scene, t_rel(), submerged, weakened)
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


def _write_diverged_outputs(scene: RunScene, recorder: "Recorder", out: Path, wall: float,
                            steps_done: int, vtk: bool, figures: bool, extra: dict) -> None:
    """The outputs of a diverged run, as far as they can be made: the figures and the VTK
    series of a run gone to NaN may fail, its summary.json (status "diverged", the diagnosis
    under "error") is written whatever happens, so the divergence is what the user sees."""
    try:
        _write_outputs(scene, recorder, out, "diverged", wall, steps_done, vtk, figures, extra)
        return
    except Exception as exc:  # noqa: BLE001 — secondary to the divergence, reported with it
        outputs_error = f"{type(exc).__name__}: {exc}"
    try:
        _write_outputs(scene, recorder, out, "diverged", wall, steps_done, False, False,
                       {**extra, "outputs_error": outputs_error})
    except Exception as exc:  # noqa: BLE001
        summary = finite({"status": "diverged", "n_steps": steps_done, "wall_time_s": wall,
                           "case": scene.case_path or None, "result_file": None,
                           "figures": [], "vtk": None, **extra,
                           "outputs_error": f"{outputs_error}; then {type(exc).__name__}: {exc}"})
        write_text(out / SUMMARY_NAME, json.dumps(summary, indent=2, allow_nan=False,
                                                   ensure_ascii=False))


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


def _install_removal_tracking(sim, recorder: Recorder) -> None:
    """Keep ``recorder.disk_id`` (original index of each current disk) through removals."""
    original = type(sim).remove_disks

    def remove_disks(mask):
        mask = np.asarray(mask, bool)
        recorder.disk_id = recorder.disk_id[~mask]
        return original(sim, mask)

    sim.remove_disks = remove_disks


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


def _write_outputs(scene: RunScene, recorder: Recorder, out: Path, status: str, wall: float,
                   steps_done: int, vtk: bool, figures: bool, extra: dict) -> RunResult:
    from slidesim.io.hdf5 import write_result

    sim = scene.sim
    data = recorder.datasets(scene)
    # static data of the disks at the start (removed disks keep their row)
    data.update(recorder.static)
    data["disks/domain_names"] = np.array(scene.domain_names, dtype=object)
    data["section/line_names"] = np.array(list(scene.lines), dtype=object)
    data["section/line_roles"] = np.array([role for role, _ in scene.lines.values()], dtype=object)
    for name, (_, pts) in scene.lines.items():
        data[f"section/lines/{name}"] = np.asarray(pts, float)
    summary = build_summary(scene, data, status, wall, steps_done)
    summary.update(finite(extra))
    result_path = out / RESULT_NAME
    summary["result_file"] = str(result_path)
    fig_paths: list[Path] = []
    vtk_path = None
    summary["figures"] = []
    summary["vtk"] = None
    attrs = {"slidesim_version": __version__, "case_text": scene.case_text,
             "case_path": scene.case_path, "dt_s": sim.dt, "status": status,
             "description": "slidesim landslide run: frames, per-step series, line resultants"}
    # figures and VTK read the result file, so write it first, then again with their paths
    attrs["summary_json"] = json.dumps(summary, allow_nan=False)
    write_result(result_path, data, attrs)
    if figures:
        from slidesim.io.run_figures import make_figures

        fig_paths = make_figures(result_path, out / "figures")
        summary["figures"] = [str(p) for p in fig_paths]
    if vtk:
        from slidesim.io.vtk import export_vtk

        vtk_path = export_vtk(result_path, out / "vtk")
        summary["vtk"] = str(vtk_path)
    if figures or vtk:
        attrs["summary_json"] = json.dumps(summary, allow_nan=False)
        write_result(result_path, data, attrs)
    write_text(out / SUMMARY_NAME, json.dumps(summary, indent=2, allow_nan=False,
                                               ensure_ascii=False))
    return RunResult(out, result_path, summary, status, fig_paths, vtk_path)


# ------------------------------------------------------------------------------------ cases
def trigger_end_time(case) -> float:
    """Time (s since the relaxed state) when every trigger of ``case`` has finished."""
    from slidesim.loads import triggers

    return triggers.end_time(case)


def settings_from_case(case, checkpoint_every: int | None = None) -> RunSettings:
    run = case.run
    stop = run.stop
    return RunSettings(
        duration_s=run.duration_s,
        stop_kinetic_energy_j=stop.kinetic_energy_j if stop else None,
        stop_max_velocity_m_s=stop.max_velocity_m_s if stop else None,
        output_interval_s=run.output_interval_s,
        trigger_end_s=trigger_end_time(case),
        checkpoint_every=checkpoint_every or max(1, int(round(10.0 / case.solver.dt_s))),
    )


def install_triggers(case, sim) -> dict:
    """Add the case's line strengths and triggers to ``sim``; their time origin is ``sim.t``.

    The triggers are those of the registry :data:`slidesim.loads.triggers.TRIGGERS` that the
    case uses, in its order. Returns {"water": the water-table load or None, "strengths":
    [LineStrength], "hooks": [callables the run loop calls before each step (the erosion
    window)], "triggers": {name: installed object}}.
    """
    from slidesim.loads import triggers
    from slidesim.loads.line_strength import LineStrength

    start = sim.t
    strengths = [strength.attach(sim) for strength in LineStrength.from_case(case, start_time=start)]
    installed = triggers.install(case, sim, start)
    return {"water": installed.water, "strengths": strengths, "hooks": installed.hooks,
            "triggers": installed.objects}


def _weakened_function(sim):
    """Per-disk weakened mask from the line-strength contact modifiers (OR over them)."""
    getters = []
    for m in sim.contact_modifiers:
        w = getattr(m, "weakened", None)
        if w is not None:
            getters.append(w)
    if not getters:
        return None

    def weakened(s):
        mask = np.zeros(s.disks.n, bool)
        for g in getters:
            value = g(s) if callable(g) else g
            value = np.asarray(value, bool)
            if value.shape == mask.shape:
                mask |= value
        return mask

    return weakened


def case_identity(case) -> str:
    """sha256 of what the case says, not of how its file is written: the canonical JSON of the
    validated case (every field, defaults filled in, paths as written). A checkpoint carries it,
    so that ``--resume`` refuses a case whose content changed but not one whose comments or
    layout did."""
    return canonical_sha256(case.model_dump(mode="json"))


def scene_from_case(case, cache_dir=None, progress: bool = True,
                    checkpoint_every: int | None = None) -> RunScene:
    """Prepare (or load the cached) relaxed scene of ``case`` and install its triggers."""
    from slidesim.scene.prepare import prepare

    from slidesim.scene.relax import RelaxationWarning

    allow_unrelaxed = bool(case.run.preparation.relaxation.allow_unrelaxed)
    start = time.perf_counter()
    with warnings.catch_warnings():
        if not allow_unrelaxed:  # not a warning but an error, raised below
            warnings.simplefilter("ignore", RelaxationWarning)
        prepared = prepare(case, cache_dir=cache_dir,
                           progress=None if not progress else _prep_progress)
    prep_wall = time.perf_counter() - start
    if not prepared.relaxation.reached and not allow_unrelaxed:
        raise RelaxationFailedError(relaxation_failure(prepared.relaxation))
    sim = prepared.sim
    sim.time_step_control = time_step_control(case)
    triggers = install_triggers(case, sim)
    water = triggers["water"]
    pore_pressure = None
    if water is not None:
        def pore_pressure(s, name, _w=water):
            # U = ∫ p dl over the line's current segments (slidesim.loads.water_table.line_forces
            # computes the same, plus the buoyancy sum this loop does not need)
            sel = s.segments.body == s.line_index(name)
            points = np.vstack([s.segments.a[sel], s.segments.b[sel][-1:]])
            return _w.pore_pressure_resultant(points, s.t)

    le = None
    le_error = None
    le_inputs = None
    from slidesim.limit_equilibrium import NotApplicable

    try:
        from slidesim.limit_equilibrium import SlabGeometry, Strengths, critical_water_height

        if case.triggers.water_table is not None:
            le_inputs = (SlabGeometry.from_case(case), Strengths.from_case(case),
                         _solid_fraction(sim, case))
            le_result = critical_water_height(*le_inputs[:2])
            le = None if le_result.height is None else float(le_result.height)
            if le is None:
                le_error = (f"no root of FS(h_w) = 1 on [0, {le_result.h_max:g}] m: FS dry "
                            f"{le_result.fs_dry:.3g}, at h_max {le_result.fs_max_height:.3g}")
    except NotApplicable as exc:  # another geometry: no number rather than a wrong one
        le_error = f"not applicable: {exc}"
    except Exception as exc:  # the LE estimate is a comparison, never a reason to fail the run
        le_error = f"{type(exc).__name__}: {exc}"
    resolved_lines = case.resolved_lines()
    cs = case.cross_section
    lines = {name: (role, np.asarray(cs.line(name).points, float))
             for name, role in case.line_roles.items()}
    case_hash = case_identity(case)
    scene = RunScene(
        sim=sim, settings=settings_from_case(case, checkpoint_every), lines=lines,
        domain_names=list(case.domain_materials), water=water, pore_pressure=pore_pressure,
        weakened=_weakened_function(sim), hooks=list(triggers["hooks"]),
        case_text=case.source_text,
        case_path=str(case.source_path or ""), le_critical_height_m=le, le_inputs=le_inputs,
        line_friction={n: d["mu_s"] for n, d in resolved_lines.items()},
        preparation={"wall_time_s": prep_wall, "relaxed": bool(prepared.relaxation.reached),
                     "from_cache": bool(getattr(prepared, "from_cache", False)),
                     "cache_key": getattr(prepared, "cache_key", None),
                     "report": prepared.summary(),
                     "le_error": le_error},
        rebuild_id=f"{getattr(prepared, 'cache_key', '')}:{case_hash}",
        case_identity=case_hash,
    )
    return scene


def time_step_control(case):
    """The run's :class:`~slidesim.time_step.AdaptiveTimeStep` from ``solver.adaptive`` (None:
    fixed Δt); its longest step is capped by the triggers' (the accelerogram's sampling
    interval)."""
    spec = case.solver.adaptive
    if spec is None:
        return None
    from slidesim.time_step import AdaptiveTimeStep

    from slidesim.loads import triggers

    dt_max = triggers.longest_step(case, case.solver.dt_s, spec.dt_max_s)
    return AdaptiveTimeStep(case.solver.dt_s, dt_max, spec.displacement_fraction)


def relaxation_failure(relaxation) -> str:
    """What a preparation that did not relax missed, criterion by criterion, and the fixes (the
    message of :class:`RelaxationFailedError`)."""
    stage, report = (("settle", relaxation.settle) if not relaxation.settle.reached
                     else ("equilibrate", relaxation.equilibrate))
    crit = report.criterion
    missed = []
    if not report.max_velocity_m_s < crit.get("max_velocity", math.inf):
        missed.append(f"max velocity {report.max_velocity_m_s:.3g} m/s ≥ its threshold "
                      f"max_velocity_m_s = {crit['max_velocity']:g}")
    if not report.kinetic_energy_ratio < crit.get("kinetic_energy_ratio", math.inf):
        missed.append(f"kinetic energy ratio {report.kinetic_energy_ratio:.3g} ≥ its threshold "
                      f"kinetic_energy_ratio = {crit['kinetic_energy_ratio']:g}")
    if not missed:
        missed.append(f"both below their thresholds only at the end, not over the "
                      f"{crit.get('window', 0):g} s window")
    return (f"the preparation's {stage} stage reached max_time_s = {crit.get('max_time', 0):g} s "
            f"of run.preparation.relaxation before its criterion: " + "; ".join(missed)
            + ". Raise run.preparation.relaxation.max_time_s or loosen the criterion, or set "
            "run.preparation.relaxation.allow_unrelaxed: true to run from the unrelaxed scene")


_LAST_LOG = [0.0]


def _prep_progress(stage: str, info: dict) -> None:
    """The preparation's stages as INFO log lines (a relaxation line at most every 5 s)."""
    if stage == "relax":
        if time.perf_counter() - _LAST_LOG[0] < 5.0:
            return
        _LAST_LOG[0] = time.perf_counter()
        text = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in list(info.items())[:6])
    elif stage == "done":
        text = f"{info.get('n_disks')} disks, from cache: {info.get('from_cache')}"
    else:
        text = ", ".join(f"{k} {v}" for k, v in info.items())
    log.info("[prepare] %s%s", stage, f": {text}" if text else "")


def run_case(case, out_dir, resume: bool = False, until: float | None = None, vtk: bool = True,
             progress: bool = True, cache_dir=None, checkpoint_every: int | None = None,
             overwrite: bool = False, figures: bool = True) -> RunResult:
    """``slidesim run``: prepare (cached) → triggers → simulate to equilibrium → outputs.

    ``case``: a :class:`~slidesim.case.Case` or a path to a case file. Before any work the
    output folder is claimed (writable, locked, no other run in it unless ``overwrite``) and,
    with ``resume``, its checkpoint is checked against the case. Raises
    :class:`~slidesim.case.CaseError` / :class:`InputError` on bad input,
    :class:`RelaxationFailedError` when the preparation does not relax (unless the case allows
    it) and :class:`SolverDivergedError` when the solver diverges. ``figures=False`` skips the
    PNG figures (``slidesim ensemble --no-figures``).
    """
    from slidesim.case import case_cache_key, load_case
    from slidesim.io.folders import claim_run_folder

    if not hasattr(case, "triggers"):
        case = load_case(case)
    with claim_run_folder(out_dir, resume=resume, overwrite=overwrite) as out:
        identity = case_identity(case)
        expected = {"scene": f"{case_cache_key(case, 'relaxed')}:{identity}", "case": identity}
        # refuse a missing or foreign checkpoint before preparing
        early = checkpoint.read(out / CHECKPOINT_NAME, expected) if resume else None
        scene = scene_from_case(case, cache_dir=cache_dir, progress=progress,
                                checkpoint_every=checkpoint_every)
        saved = None
        if resume:
            saved = _read_checkpoint(scene, out, early if scene.identity() == expected else None)
        return _run_claimed(scene, out, saved, until, vtk, progress, figures, {})
