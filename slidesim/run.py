"""Landslide runs: preparation (cached) → triggers → simulation to a new equilibrium → outputs.

:func:`run_case` is what ``slidesim run CASE`` does; :func:`run_scene` is the same loop on any
:class:`RunScene` built in code (tests build tiny ones with the Simulation API).

The loop, per step: check the end criteria (below), step, record the per-step series, write an
output frame every ``output_interval_s``, write a checkpoint every ``checkpoint_every`` steps.
At the end: ``result.h5`` (:mod:`slidesim.io.hdf5`), ``summary.json``, ``figures/``
(:mod:`slidesim.io.run_figures`) and ``vtk/`` (:mod:`slidesim.io.vtk`).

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

CHECKPOINT_NAME = checkpoint.NAME
RESULT_NAME = "result.h5"
SUMMARY_NAME = "summary.json"
UNRELAXED_SUFFIX = "_unrelaxed"
"""Appended to the status of a run from a preparation that missed its relaxation criterion
(``run.preparation.relaxation.allow_unrelaxed: true``), e.g. ``equilibrium_unrelaxed``."""

DESTABILISATION_SPEED_M_S = 0.01
"""Mean disk speed that ends the static phase (start of destabilisation), m/s."""
FAILURE_SPEED_M_S = 0.1
"""Mean disk speed that defines failure (the critical water height), m/s."""
PROPAGATION_SPEED_M_S = 1.0
"""Mean disk speed that starts the propagation phase (the avalanche), m/s."""
SMOOTHING_S = 1.0
"""Window of the moving average applied to the mean speed before the thresholds, s."""

CRITERIA_DOC = f"""
## Definitions

**End of a run.** After every step, and only once every trigger has finished (the water table
has reached its final height, the accelerogram has ended, the erosion window has left its
line), the run stops at *equilibrium* when the total kinetic energy is below
`run.stop.kinetic_energy_j` **and** every disk is slower than `run.stop.max_velocity_m_s` (each
only where given). It always stops at `run.duration_s` (status *duration*), and at `--until T`
(status *until*: a deliberate interruption; `--resume` continues). Times are counted from the
relaxed state.

**Phases** (thesis fig. 5.11), from the mean disk speed v̄ (trailing average over
{SMOOTHING_S:g} s): *propagation* starts when v̄ first exceeds {PROPAGATION_SPEED_M_S:g} m/s;
*triggering* (failure) where v̄ last rose above {FAILURE_SPEED_M_S:g} m/s before that;
*destabilisation* where v̄ last rose above {DESTABILISATION_SPEED_M_S:g} m/s before failure;
*static* before. Excursions that die out (a settling transient at the trigger start,
stick-slip events during the rise) therefore stay in the static phase. Without propagation,
failure is the first rise above {FAILURE_SPEED_M_S:g} m/s that lasts to the end of the run.

**Critical water height** `critical_water_height_m`: the water table height at failure (the
start of the triggering phase); null if the slope never failed. `critical_water_height_le_m` is the limit-equilibrium estimate of the
same section (`slidesim.limit_equilibrium.critical_water_height`).

**Static-phase checks** (`static_phase`): over the static phase (from the first quiet moment
after the rise began, v̄ < {DESTABILISATION_SPEED_M_S:g} m/s, to 90 % of the time to destabilisation, end values averaged over {SMOOTHING_S:g} s): the changes
ΔT_SR, ΔN'_SR of the rupture surface's tangential and effective normal resultants, the ratio
ΔT_SR / (μ_SR ΔN'_SR) (thesis: ≈ 1), and the along-dip balance: the change of the buttress
resultant projected on the down-dip direction of SR against −ΔT_SR (ratio ≈ 1).
ΔT = μ ΔN' holds for the contacts at their Coulomb bound, so the check also reports SR's
mobilisation T_SR/(μ_SR N'_SR) over the window (`mobilisation_start/min/max`, smoothed), the
water level from which it stays at the limit (≥ 0.99, `mobilised_from_water_level_m`) and the
least-squares slope dT_SR/dN'_SR over μ_SR from there on
(`ratio_slope_dT_dN_over_mu_mobilised`, ≈ 1).

**Energy balance** (`energy_balance`, SPEC §6 gate): every step, KE⁺ − KE⁻ = W_loads +
W_contacts exactly (`slidesim.step.energy`; θ = 1/2, so gravity's work is Σ m g · Δx).
Summed over the run: `gravity_work_j` (the potential energy released), `other_loads_work_j`
(buoyancy, seismic), `dissipated_j` = −Σ W_contacts, `created_j` = Σ of the positive step
values of W_contacts (energy the solver put in: overlap push-out, unconverged sweeps) and
`created_fraction` = created / gravity work, kinetic energy at the start, end and peak, and
`closure_relative` = |ΔKE − ΣW| / gravity work.

**Runout**: see `slidesim.analysis.runout` (front = 99 % quantile of the leading edges x + r;
centre of mass travel along x).
"""

SUMMARY_KEYS: tuple[tuple[str, str, str], ...] = (
    ("status", "", "how the run ended: equilibrium, duration, until or diverged; with the "
     "suffix _unrelaxed (e.g. equilibrium_unrelaxed) when the preparation missed its relaxation "
     "criterion and the case allows it (run.preparation.relaxation.allow_unrelaxed)"),
    ("error", "", "the solver's diagnosis when status is diverged, else null"),
    ("outputs_error", "", "why a diverged run's figures or VTK series could not be made, else "
     "null"),
    ("preparation_relaxed", "", "whether the preparation reached its relaxation criterion; "
     "null for a scene not prepared from a case"),
    ("n_disks", "1", "disks at the start of the run"),
    ("n_steps", "1", "time steps after the relaxed state"),
    ("sim_time_s", "s", "simulated time after the relaxed state"),
    ("wall_time_s", "s", "wall-clock time of the simulation (all resumed parts together)"),
    ("wall_time_preparation_s", "s", "wall-clock time of the preparation (≈ 0 from the cache)"),
    ("prepared_from_cache", "", "whether the relaxed scene came from the cache"),
    ("critical_water_height_m", "m", "DEM water height at failure (definition above); null if "
     "the slope never failed"),
    ("critical_time_s", "s", "time of failure; null if never"),
    ("critical_water_height_le_m", "m", "limit-equilibrium critical water height of the section; "
     "null if not available"),
    ("phases", "s", "start time of each phase (static, destabilisation, triggering, "
     "propagation); null where not reached"),
    ("runout_front_m", "m", "front travel along x"),
    ("runout_com_m", "m", "centre-of-mass travel along x"),
    ("runout", "m", "front and centre-of-mass positions and travels"),
    ("max_velocity_mps", "m/s", "largest disk speed of the run"),
    ("max_velocity_time_s", "s", "when it occurred"),
    ("max_mean_velocity_mps", "m/s", "largest mean disk speed"),
    ("max_overlap_m", "m", "largest overlap of the run"),
    ("nonconverged_steps", "1", "steps where Gauss–Seidel reached max_sweeps"),
    ("mean_sweeps", "1", "mean Gauss–Seidel sweeps per step"),
    ("final_water_level_m", "m", "water table height at the end"),
    ("final_line_resultants", "N", "per line: normal_effective, tangential, pore_pressure at the "
     "end (averaged over the last 10 steps)"),
    ("static_phase", "N", "static-phase force balance (definition above)"),
    ("energy_balance", "J", "energy budget of the run: work of gravity and of the other loads "
     "(buoyancy, seismic), energy dissipated and created by the contacts, kinetic energy, and "
     "the closure error (definition above)"),
    ("case", "", "path of the case file"),
    ("cache_key", "", "cache key of the relaxed scene"),
    ("preparation_report", "", "the preparation's report (deposition, relaxation)"),
    ("limit_equilibrium_error", "", "why the limit-equilibrium estimate is missing, or null"),
    ("limit_equilibrium", "m, N", "the limit-equilibrium estimate beside the DEM: critical "
     "heights from the case, with the DEM's solid fraction, and with the DEM's toe capacity "
     "(slidesim.limit_equilibrium.dem_comparison); null without a water table"),
    ("result_file", "", "path of result.h5"),
    ("figures", "", "paths of the figures"),
    ("vtk", "", "path of the .pvd file, or null"),
)
"""Keys of summary.json: (key, units, meaning)."""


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
    marked; water: the water-table load or None (needs ``level(t)``, ``submerged(sim)``);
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


# ------------------------------------------------------------------------------------ buffers
class Recorder:
    """Per-step series and output frames, as Python lists (cheap appends; checkpointed by
    :mod:`slidesim.io.checkpoint` as one array per list)."""

    STEP_KEYS = ("time", "water_level", "kinetic_energy", "max_velocity", "mean_velocity",
                 "sweeps", "residual", "converged", "max_overlap", "n_contacts", "n_bonds",
                 "n_submerged", "n_weakened", "work_gravity", "work_loads", "work_contacts")

    def __init__(self, n_disks: int, line_names: list[str]):
        self.n0 = n_disks
        self.line_names = list(line_names)
        self.steps: dict[str, list] = {k: [] for k in self.STEP_KEYS}
        self.lines: dict[str, dict[str, list]] = {
            name: {"normal_effective": [], "tangential": [], "pore_pressure": [], "force": []}
            for name in line_names}
        self.frames: dict[str, list] = {k: [] for k in (
            "time", "position", "rotation", "velocity", "spin", "displacement", "submerged",
            "weakened", "water_level", "contact_disk", "contact_other", "contact_end",
            "contact_normal_force", "contact_bonded")}
        self.disk_id = np.arange(n_disks)
        self.static: dict[str, np.ndarray] = {}

    def capture_static(self, sim) -> None:
        """Static per-disk data at the start of the run (kept for disks removed later)."""
        self.static = {"disks/radius": sim.disks.r.copy(), "disks/mass": sim.disks.mass.copy(),
                       "disks/domain": sim.disks.group.astype(np.int32).copy(),
                       "disks/reference_position": sim.disks.x_ref.copy()}

    def state(self) -> dict:
        return {"n0": self.n0, "line_names": self.line_names, "steps": self.steps,
                "lines": self.lines, "frames": self.frames, "disk_id": self.disk_id,
                "static": self.static}

    @classmethod
    def from_state(cls, state: dict) -> "Recorder":
        rec = cls(state["n0"], state["line_names"])
        rec.steps, rec.lines, rec.frames = state["steps"], state["lines"], state["frames"]
        rec.disk_id, rec.static = state["disk_id"], state["static"]
        return rec

    def _full(self, values, fill=np.nan):
        """Per-disk values of the current disks → (n0, ...), ``fill`` for removed disks."""
        values = np.asarray(values)
        dtype = float if isinstance(fill, float) and fill != fill else values.dtype
        out = np.full((self.n0,) + values.shape[1:], fill, dtype=dtype)
        out[self.disk_id] = values
        return out

    def record_step(self, scene: RunScene, stats, t_rel: float, submerged, weakened) -> None:
        sim = scene.sim
        speed = np.sqrt(np.einsum("ij,ij->i", sim.disks.v, sim.disks.v))
        row = self.steps
        row["time"].append(t_rel)
        row["water_level"].append(scene.water_level())
        row["kinetic_energy"].append(stats.kinetic_energy)
        row["max_velocity"].append(stats.max_velocity)
        row["mean_velocity"].append(float(speed.mean()) if len(speed) else 0.0)
        row["sweeps"].append(stats.sweeps)
        row["residual"].append(stats.residual)
        row["converged"].append(stats.converged)
        row["max_overlap"].append(stats.max_overlap)
        row["n_contacts"].append(stats.n_contacts)
        row["n_bonds"].append(stats.n_bonds)
        row["n_submerged"].append(int(np.count_nonzero(submerged)))
        row["n_weakened"].append(int(np.count_nonzero(weakened)))
        row["work_gravity"].append(float(sim.load_work.get("Gravity", 0.0)))
        row["work_loads"].append(stats.load_work)
        row["work_contacts"].append(stats.contact_work)
        for name in self.line_names:
            res = sim.line_resultant(name)
            pore = scene.pore_pressure(sim, name) if scene.pore_pressure is not None else 0.0
            d = self.lines[name]
            d["normal_effective"].append(float(res.normal))
            d["tangential"].append(float(res.tangential))
            d["pore_pressure"].append(float(pore))
            d["force"].append(np.asarray(res.force, float).copy())

    def record_frame(self, scene: RunScene, t_rel: float, submerged, weakened) -> None:
        from slidesim.state import DISK_DISK

        sim = scene.sim
        disks = sim.disks
        fr = self.frames
        fr["time"].append(t_rel)
        fr["position"].append(self._full(disks.x))
        fr["rotation"].append(self._full(disks.theta))
        fr["velocity"].append(self._full(disks.v))
        fr["spin"].append(self._full(disks.omega))
        fr["displacement"].append(self._full(sim.displacement()))
        fr["submerged"].append(self._full(np.asarray(submerged, np.uint8), fill=0))
        fr["weakened"].append(self._full(np.asarray(weakened, np.uint8), fill=0))
        fr["water_level"].append(scene.water_level())
        c = sim.contacts
        force = c.impulse[:, 0] / sim.dt if c.n else np.zeros(0)
        keep = force > 0
        i, j, kind = c.i[keep], c.j[keep], c.kind[keep]
        dd = kind == DISK_DISK
        other = np.where(dd, self.disk_id[np.where(dd, j, 0)], -1)
        # far end: centre of j, or the contact point on the line (centre − (r + gap) n)
        end = np.where(dd[:, None], disks.x[np.where(dd, j, 0)],
                       disks.x[i] - (disks.r[i] + c.gap[keep])[:, None] * c.normal[keep])
        fr["contact_disk"].append(self.disk_id[i].astype(np.int32))
        fr["contact_other"].append(other.astype(np.int32))
        fr["contact_end"].append(end)
        fr["contact_normal_force"].append(force[keep])
        fr["contact_bonded"].append((c.bond[keep] >= 0).astype(np.uint8))

    def datasets(self, scene: RunScene) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k, v in self.steps.items():
            dtype = bool if k == "converged" else (np.int32 if k in (
                "sweeps", "n_contacts", "n_bonds", "n_submerged", "n_weakened") else float)
            out[f"series/{k}"] = np.asarray(v, dtype)
        for name, d in self.lines.items():
            for k, v in d.items():
                out[f"series/lines/{name}/{k}"] = (np.asarray(v, float).reshape(-1, 2)
                                                   if k == "force" else np.asarray(v, float))
        fr = self.frames
        for k in ("time", "position", "rotation", "velocity", "spin", "displacement",
                  "submerged", "weakened", "water_level"):
            out[f"frames/{k}"] = np.asarray(fr[k])
        counts = [len(a) for a in fr["contact_disk"]]
        out["frames/contact_offset"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for k in ("contact_disk", "contact_other", "contact_normal_force", "contact_bonded"):
            out[f"frames/{k}"] = np.concatenate(fr[k]) if fr[k] else np.zeros(0)
        out["frames/contact_end"] = (np.concatenate(fr["contact_end"]) if fr["contact_end"]
                                     else np.zeros((0, 2)))
        return out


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
    submerged = (np.asarray(scene.water.submerged(sim), bool) if scene.water is not None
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
    dt = sim.dt
    half = 0.5 * dt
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
                if t_rel() >= next_frame * settings.output_interval_s - half:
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
    if error is None:
        write_checkpoint(wall)  # before the closing frame, so a resumed run records the same frames
    if recorder.frames["time"][-1] < t_rel() - half:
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
        summary = _finite({"status": "diverged", "n_steps": steps_done, "wall_time_s": wall,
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


# ------------------------------------------------------------------------------------ outputs
def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or len(y) < 2:
        return np.asarray(y, float)
    kernel = np.ones(n) / n
    pad = np.concatenate([np.full(n - 1, y[0]), y])
    return np.convolve(pad, kernel, mode="valid")


def _last_rise_before(smooth: np.ndarray, threshold: float, end: int) -> int | None:
    """Index where ``smooth`` last rose above ``threshold`` before index ``end`` (it stays
    above from there to ``end``), or None if it is not above at ``end``."""
    if end < 0 or smooth[end] <= threshold:
        return None
    below = np.flatnonzero(smooth[:end + 1] <= threshold)
    return int(below[-1]) + 1 if len(below) else 0


def phase_times(time_s: np.ndarray, mean_velocity: np.ndarray, dt: float) -> dict[str, float | None]:
    """Start of the four phases of fig. 5.11 from the smoothed mean speed (see CRITERIA_DOC).

    Propagation starts when the smoothed mean speed v̄ first exceeds PROPAGATION_SPEED_M_S;
    triggering (failure) where v̄ last rose above FAILURE_SPEED_M_S before that, and
    destabilisation where it last rose above DESTABILISATION_SPEED_M_S before failure — so
    transients that die out (an initial settling, stick-slip events during the rise) do not
    count. Without propagation, failure is the first rise above FAILURE_SPEED_M_S that stays
    above it until the end of the run (a slide that keeps moving slowly).
    """
    time_s = np.asarray(time_s, float)
    out: dict[str, float | None] = {"static": float(time_s[0]) if len(time_s) else 0.0,
                                    "destabilisation": None, "triggering": None,
                                    "propagation": None}
    if len(time_s) == 0:
        return out
    smooth = _moving_average(np.asarray(mean_velocity, float), max(1, int(round(SMOOTHING_S / dt))))
    fast = np.flatnonzero(smooth > PROPAGATION_SPEED_M_S)
    if len(fast):
        i_prop = int(fast[0])
        out["propagation"] = float(time_s[i_prop])
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, i_prop)
    else:
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, len(smooth) - 1)
    if i_fail is None:
        return out
    out["triggering"] = float(time_s[i_fail])
    i_destab = _last_rise_before(smooth, DESTABILISATION_SPEED_M_S, i_fail)
    out["destabilisation"] = float(time_s[i_destab if i_destab is not None else i_fail])
    return out


def _down_dip(points: np.ndarray) -> np.ndarray:
    d = np.asarray(points[-1], float) - np.asarray(points[0], float)
    d = d / np.linalg.norm(d)
    return d if d[1] <= 0 else -d


def static_phase_check(data: dict[str, np.ndarray], lines: dict[str, tuple[str, np.ndarray]],
                       mu_sr: float | None, phases: dict, dt: float) -> dict | None:
    """ΔT_SR vs μ_SR ΔN'_SR and the along-dip balance over the static phase (CRITERIA_DOC)."""
    roles = {role: name for name, (role, _) in lines.items()}
    sr, bf = roles.get("rupture_surface"), roles.get("buttress")
    t = data["series/time"]
    level = data["series/water_level"]
    if sr is None or len(t) < 4:
        return None
    # start: the first quiet moment (smoothed mean speed below the destabilisation threshold)
    # once the rise has begun, so that a settling transient at the trigger start is skipped
    w = max(1, int(round(SMOOTHING_S / dt)))
    smooth = _moving_average(np.asarray(data["series/mean_velocity"], float), w)
    quiet = np.flatnonzero((smooth < DESTABILISATION_SPEED_M_S) & (level > 0))
    i0 = int(quiet[0]) if len(quiet) else 0
    end_t = phases.get("destabilisation") or phases.get("triggering") or float(t[-1])
    t_end = t[i0] + 0.9 * (end_t - t[i0])
    i1 = int(np.searchsorted(t, t_end))
    i1 = min(max(i1, i0 + 1), len(t) - 1)

    def avg(y, i, forward):
        sl = slice(i, min(len(y), i + w)) if forward else slice(max(0, i - w + 1), i + 1)
        return float(np.mean(y[sl], axis=0)) if np.ndim(y) == 1 else np.mean(y[sl], axis=0)

    T = data[f"series/lines/{sr}/tangential"]
    N = data[f"series/lines/{sr}/normal_effective"]
    U = data[f"series/lines/{sr}/pore_pressure"]
    dT, dN = avg(T, i1, False) - avg(T, i0, True), avg(N, i1, False) - avg(N, i0, True)
    out: dict[str, Any] = {
        "t_start_s": float(t[i0]), "t_end_s": float(t[i1]),
        "water_level_start_m": float(level[i0]), "water_level_end_m": float(level[i1]),
        "delta_T_SR_n": dT, "delta_N_eff_SR_n": dN,
        "delta_U_SR_n": avg(U, i1, False) - avg(U, i0, True), "mu_SR": mu_sr,
    }
    if mu_sr is not None and dN != 0:
        out["ratio_dT_over_mu_dN"] = dT / (mu_sr * dN)
    if mu_sr is not None:
        out.update(_sr_mobilisation(T, N, level, mu_sr, i0, i1, w))
    if bf is not None:
        d = _down_dip(lines[sr][1])
        F = data[f"series/lines/{bf}/force"]
        dF = avg(F, i1, False) - avg(F, i0, True)
        dbf = float(np.dot(dF, d))
        out["delta_BF_down_dip_n"] = dbf
        out["delta_N_eff_BF_n"] = (avg(data[f"series/lines/{bf}/normal_effective"], i1, False)
                                   - avg(data[f"series/lines/{bf}/normal_effective"], i0, True))
        if dT != 0:
            out["ratio_dBF_over_minus_dT"] = dbf / (-dT)
        # every line's down-dip change: the weight's down-dip component is constant, so they sum to 0
        total = 0.0
        for name in lines:
            total += float(np.dot(avg(data[f"series/lines/{name}/force"], i1, False)
                                  - avg(data[f"series/lines/{name}/force"], i0, True), d))
        out["delta_all_lines_down_dip_n"] = total
    return out


MOBILISED = 0.99
"""SR counts as at its friction limit once T_SR / (μ_SR N'_SR) reaches this fraction."""


def _sr_mobilisation(T, N, level, mu_sr, i0, i1, w) -> dict[str, Any]:
    """How much of SR's friction is used over the static window, T/(μ N') (smoothed), and the
    least-squares slope dT/dN' (over μ) once SR is at its limit: ΔT = μ ΔN' holds only for the
    contacts at their Coulomb bound, and a prepared slab may start with spare friction."""
    T = np.asarray(T[i0:i1 + 1], float)
    N = np.asarray(N[i0:i1 + 1], float)
    if len(T) < 2 or not np.all(N > 0):
        return {}
    used = _moving_average(T / (mu_sr * N), w)
    out: dict[str, Any] = {"mobilisation_start": float(used[0]),
                           "mobilisation_min": float(used.min()),
                           "mobilisation_max": float(used.max())}
    at_limit = np.flatnonzero(used >= MOBILISED)
    if len(at_limit) and len(T) - at_limit[0] > 2 * w:
        k = int(at_limit[0])
        slope = np.polyfit(N[k:], T[k:], 1)[0]
        out["mobilised_from_water_level_m"] = float(level[i0 + k])
        out["mobilisation_after_limit_min"] = float(used[k:].min())
        out["ratio_slope_dT_dN_over_mu_mobilised"] = float(slope / mu_sr)
    return out


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    return obj


def build_summary(scene: RunScene, data: dict[str, np.ndarray], status: str, wall: float,
                  steps_done: int) -> dict:
    """summary.json content (keys in :data:`SUMMARY_KEYS`) from the result datasets."""
    from slidesim.analysis.runout import runout

    sim = scene.sim
    t = data["series/time"]
    vmax, vmean = data["series/max_velocity"], data["series/mean_velocity"]
    level = data["series/water_level"]
    phases = phase_times(t, vmean, sim.dt) if len(t) else {}
    t_fail = phases.get("triggering")
    h_c = None
    if t_fail is not None and scene.water is not None:
        h_c = float(level[np.searchsorted(t, t_fail)])
    pos = data["frames/position"]
    ro = runout(pos[0], pos[-1], data["disks/radius"], data["disks/mass"])
    final_lines = {}
    for name in scene.lines:
        final_lines[name] = {k + "_n": float(np.mean(data[f"series/lines/{name}/{k}"][-10:]))
                             if len(t) else 0.0
                             for k in ("normal_effective", "tangential", "pore_pressure")}
    mu_sr = next((scene.line_friction.get(n) for n, (role, _) in scene.lines.items()
                  if role == "rupture_surface"), None)
    k = int(np.argmax(vmax)) if len(vmax) else 0
    return _finite({
        "status": status,
        "error": None,
        "outputs_error": None,
        "preparation_relaxed": scene.preparation.get("relaxed"),
        "n_disks": int(len(data["disks/radius"])),
        "n_steps": int(steps_done),
        "sim_time_s": float(t[-1]) if len(t) else 0.0,
        "wall_time_s": wall,
        "wall_time_preparation_s": scene.preparation.get("wall_time_s", 0.0),
        "prepared_from_cache": scene.preparation.get("from_cache"),
        "critical_water_height_m": h_c,
        "critical_time_s": t_fail,
        "critical_water_height_le_m": scene.le_critical_height_m,
        "phases": phases,
        "runout_front_m": ro.front_travel_m,
        "runout_com_m": ro.com_travel_x_m,
        "runout": ro.as_dict(),
        "max_velocity_mps": float(vmax[k]) if len(vmax) else 0.0,
        "max_velocity_time_s": float(t[k]) if len(t) else None,
        "max_mean_velocity_mps": float(vmean.max()) if len(vmean) else 0.0,
        "max_overlap_m": float(data["series/max_overlap"].max()) if len(t) else 0.0,
        "nonconverged_steps": int(np.count_nonzero(~data["series/converged"].astype(bool))),
        "mean_sweeps": float(data["series/sweeps"].mean()) if len(t) else 0.0,
        "final_water_level_m": float(level[-1]) if len(level) else 0.0,
        "final_line_resultants": final_lines,
        "case": scene.case_path or None,
        "cache_key": scene.preparation.get("cache_key"),
        "preparation_report": scene.preparation.get("report"),
        "limit_equilibrium_error": scene.preparation.get("le_error"),
        "static_phase": (static_phase_check(data, scene.lines, mu_sr, phases, sim.dt)
                         if scene.water is not None else None),
        "energy_balance": energy_balance(data),
        "limit_equilibrium": _le_comparison(scene, data, phases, sim.dt),
    })


def _solid_fraction(sim, case) -> tuple[float, float]:
    """ν of the prepared slab: disk area over the area of the section's domains, and the
    packing's own (:func:`slidesim.scene.relax.packing_solid_fraction`)."""
    from slidesim.scene.relax import packing_solid_fraction

    area = sum(float(d.polygon.area) for d in case.cross_section.domains)
    filled = float(np.sum(np.pi * sim.disks.r ** 2) / area) if area > 0 else float("nan")
    return filled, packing_solid_fraction(sim.disks.x, sim.disks.r)


def _le_comparison(scene, data, phases, dt) -> dict | None:
    """:func:`slidesim.limit_equilibrium.dem_comparison` with the DEM's toe capacity: the
    largest down-dip buttress thrust (smoothed over SMOOTHING_S) before failure."""
    if scene.le_inputs is None:
        return None
    from slidesim.limit_equilibrium import dem_comparison

    geometry, strengths, nu = scene.le_inputs
    roles = {role: name for name, (role, _) in scene.lines.items()}
    sr, bf = roles.get("rupture_surface"), roles.get("buttress")
    toe = None
    t = data["series/time"]
    t_fail = phases.get("triggering")
    if sr is not None and bf is not None and t_fail is not None and len(t):
        thrust = data[f"series/lines/{bf}/force"] @ _down_dip(scene.lines[sr][1])
        w = max(1, int(round(SMOOTHING_S / dt)))
        before = int(np.searchsorted(t, t_fail)) + 1
        toe = float(np.max(_moving_average(thrust[:before], w)))
    try:
        return dem_comparison(geometry, strengths, nu[0], toe, nu[1])
    except Exception as exc:  # a comparison, never a reason to fail the run
        return {"error": f"{type(exc).__name__}: {exc}"}


def energy_balance(data: dict[str, np.ndarray]) -> dict[str, float] | None:
    """The run's energy budget from the per-step ledger (:func:`slidesim.step.energy`).

    KE_end − KE_start = W_gravity + W_other loads + W_contacts, step by step exactly (θ = 1/2:
    W_gravity = Σ m g · Δx). dissipated_j = −Σ W_contacts (friction, inelastic collisions,
    broken bonds); created_j = Σ of the steps' positive W_contacts, energy the solver put in
    (push out of overlaps, unconverged sweeps), as a fraction of W_gravity in created_fraction;
    closure_relative = |ΔKE − ΣW| / W_gravity (rounding, and the kinetic energy of disks
    removed between steps by erosion). KE_start: the kinetic energy before the first recorded
    step, KE₁ − W₁.
    """
    if not len(data["series/time"]):
        return None
    wg = float(np.sum(data["series/work_gravity"]))
    wl = float(np.sum(data["series/work_loads"]))
    wc = np.asarray(data["series/work_contacts"], float)
    ke = np.asarray(data["series/kinetic_energy"], float)
    ke_start = max(0.0, float(ke[0] - data["series/work_loads"][0] - wc[0]))
    ke_end = float(ke[-1])
    scale = abs(wg) if wg != 0 else max(abs(wl), 1.0)
    created = float(wc[wc > 0].sum())
    return {"gravity_work_j": wg, "other_loads_work_j": wl - wg,
            "dissipated_j": -float(wc.sum()), "created_j": created,
            "created_fraction": created / scale,
            "kinetic_energy_start_j": ke_start, "kinetic_energy_end_j": ke_end,
            "kinetic_energy_peak_j": float(np.max(data["series/kinetic_energy"])),
            "closure_relative": abs(ke_end - ke_start - wl - float(wc.sum())) / scale}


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
    summary.update(_finite(extra))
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
    end = 0.0
    tr = case.triggers
    wt = tr.water_table
    if wt is not None:
        if wt.schedule:
            end = max(end, wt.start_s + wt.schedule[-1][0])
        else:
            end = max(end, wt.start_s + wt.final_height_m / wt.rise_rate_m_s)
    if tr.seismic is not None:
        rows = np.loadtxt(case.path_of(tr.seismic.accelerogram), delimiter=",", ndmin=2,
                          comments="#", skiprows=_header_rows(case.path_of(tr.seismic.accelerogram)))
        end = max(end, tr.seismic.start_s + float(rows[-1, 0]))
    if tr.erosion is not None:
        er = tr.erosion
        pts = np.asarray(case.cross_section.line(er.line).points, float)
        length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        end = max(end, max(0.0, length - er.start_m) / er.speed_m_s)
    return end


def _header_rows(path: Path) -> int:
    with open(path) as fh:
        first = fh.readline()
    try:
        [float(v) for v in first.replace(";", ",").split(",")]
        return 0
    except ValueError:
        return 1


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
    """Add the case's triggers and line strengths to ``sim``; their time origin is ``sim.t``.

    Returns {"water": WaterTable or None, "strengths": [LineStrength], "erosion": ErosionWindow
    or None}: the erosion window is a hook the run loop calls before each step.
    """
    from slidesim.loads.line_strength import LineStrength

    start = sim.t
    out: dict[str, Any] = {"water": None, "strengths": [], "erosion": None}
    for strength in LineStrength.from_case(case, start_time=start):
        out["strengths"].append(strength.attach(sim))
    tr = case.triggers
    if tr.water_table is not None:
        from slidesim.loads.water_table import WaterTable

        out["water"] = WaterTable.from_case(case, start_time=start)
        sim.add_load(out["water"])
    if tr.seismic is not None:
        from slidesim.loads.seismic import SeismicLoad

        sim.add_load(SeismicLoad.from_case(case, start_time=start))
    if tr.erosion is not None:
        from slidesim.loads.erosion import ErosionWindow

        d_max = max(m.grains.d_max_m for m in case.materials.values())
        out["erosion"] = ErosionWindow.from_case(case, thickness=d_max, start_time=start)
    return out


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
        weakened=_weakened_function(sim), hooks=[h for h in [triggers["erosion"]] if h is not None],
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


def _report_dict(report) -> Any:
    if report is None:
        return None
    if isinstance(report, dict):
        return report
    if hasattr(report, "as_dict"):
        return report.as_dict()
    if hasattr(report, "__dataclass_fields__"):
        from dataclasses import asdict

        try:
            return asdict(report)
        except TypeError:
            return str(report)
    return str(report)


_LAST_PRINT = [0.0]


def _prep_progress(stage: str, info: dict) -> None:  # pragma: no cover - printing only
    import sys

    if stage == "relax":
        if time.perf_counter() - _LAST_PRINT[0] < 5.0:
            return
        _LAST_PRINT[0] = time.perf_counter()
        text = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in list(info.items())[:6])
    elif stage == "done":
        text = f"{info.get('n_disks')} disks, from cache: {info.get('from_cache')}"
    else:
        text = ", ".join(f"{k} {v}" for k, v in info.items())
    print(f"[prepare] {stage}: {text}", file=sys.stderr, flush=True)


def run_case(case, out_dir, resume: bool = False, until: float | None = None, vtk: bool = True,
             progress: bool = True, cache_dir=None, checkpoint_every: int | None = None,
             overwrite: bool = False) -> RunResult:
    """``slidesim run``: prepare (cached) → triggers → simulate to equilibrium → outputs.

    ``case``: a :class:`~slidesim.case.Case` or a path to a case file. Before any work the
    output folder is claimed (writable, locked, no other run in it unless ``overwrite``) and,
    with ``resume``, its checkpoint is checked against the case. Raises
    :class:`~slidesim.case.CaseError` / :class:`InputError` on bad input,
    :class:`RelaxationFailedError` when the preparation does not relax (unless the case allows
    it) and :class:`SolverDivergedError` when the solver diverges.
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
        return _run_claimed(scene, out, saved, until, vtk, progress, True, {})
