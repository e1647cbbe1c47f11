"""A run's scene from a case: the prepared (cached) relaxed scene, the line strengths and the
registered triggers installed, the run settings, the limit-equilibrium estimate
(:func:`slidesim.report.le_comparison.scene_estimate`)."""

from __future__ import annotations

import logging
import math
import time
import warnings

import numpy as np

from slidesim.case.cache_key import canonical_sha256
from slidesim.case.loaded import LoadedCase
from slidesim.errors import RelaxationFailedError
from slidesim.run.scene import RunScene, RunSettings

log = logging.getLogger("slidesim.run")


def trigger_end_time(loaded: LoadedCase) -> float:
    """Time (s since the relaxed state) when every trigger of a loaded case has finished."""
    from slidesim.loads import triggers

    return triggers.end_time(loaded.case, loaded.section)


def settings_from_case(loaded: LoadedCase, checkpoint_every: int | None = None) -> RunSettings:
    """The run settings of a loaded case (its ``run`` section, the triggers' end)."""
    case = loaded.case
    run = case.run
    stop = run.stop
    return RunSettings(
        duration_s=run.duration_s,
        stop_kinetic_energy_j=stop.kinetic_energy_j if stop else None,
        stop_max_velocity_m_s=stop.max_velocity_m_s if stop else None,
        output_interval_s=run.output_interval_s,
        trigger_end_s=trigger_end_time(loaded),
        checkpoint_every=checkpoint_every or max(1, int(round(10.0 / case.solver.dt_s))),
    )


def install_triggers(loaded: LoadedCase, sim) -> dict:
    """Add a loaded case's line strengths and triggers to ``sim``; their time origin is
    ``sim.t``.

    The triggers are those of the registry :data:`slidesim.loads.triggers.TRIGGERS` that the
    case uses, in its order. Returns {"water": the water-table load or None, "strengths":
    [LineStrength], "hooks": [callables the run loop calls before each step (the erosion
    window)], "masks": [sources of output masks, each trigger's], "triggers": {name: installed
    object}}.
    """
    from slidesim.loads import triggers
    from slidesim.loads.line_strength import LineStrength

    start = sim.t
    strengths = [strength.attach(sim)
                 for strength in LineStrength.from_case(loaded.case, start_time=start)]
    installed = triggers.install(loaded.case, loaded.section, sim, start)
    return {"water": installed.water, "strengths": strengths, "hooks": installed.hooks,
            "masks": installed.masks, "triggers": installed.objects}


def _weakened_function(sim):
    """Per-disk weakened mask from the line-strength contact modifiers (OR over them); None
    without any."""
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


def _output_masks(trigger_masks: list, weakened) -> list:
    """The sources of a case's output masks: its triggers', then the line strengths' weakened
    disks (``weakened``: :func:`_weakened_function`, or None)."""
    from slidesim.loads.line_strength import WEAKENED

    sources = list(trigger_masks)
    if weakened is not None:
        sources.append(lambda s: {WEAKENED.name: weakened(s)})
    return sources


def case_identity(case) -> str:
    """sha256 of what the case says, not of how its file is written: the canonical JSON of the
    validated case (every field, defaults filled in, paths as written). A checkpoint carries it,
    so that ``--resume`` refuses a case whose content changed but not one whose comments or
    layout did."""
    return canonical_sha256(case.model_dump(mode="json"))


def scene_from_case(loaded: LoadedCase, cache_dir=None, progress: bool = True,
                    checkpoint_every: int | None = None) -> RunScene:
    """Prepare (or load the cached) relaxed scene of a loaded case and install its triggers."""
    from slidesim.scene.prepare import prepare
    from slidesim.scene.relax import RelaxationWarning

    case = loaded.case
    allow_unrelaxed = bool(case.run.preparation.relaxation.allow_unrelaxed)
    start = time.perf_counter()
    with warnings.catch_warnings():
        if not allow_unrelaxed:  # not a warning but an error, raised below
            warnings.simplefilter("ignore", RelaxationWarning)
        prepared = prepare(loaded, cache_dir=cache_dir,
                           progress=None if not progress else _prep_progress)
    prep_wall = time.perf_counter() - start
    if not prepared.relaxation.reached and not allow_unrelaxed:
        raise RelaxationFailedError(relaxation_failure(prepared.relaxation))
    sim = prepared.sim
    sim.time_step_control = time_step_control(case)
    triggers = install_triggers(loaded, sim)
    water = triggers["water"]
    pore_pressure = None
    if water is not None:
        def pore_pressure(s, name, _w=water):
            # U = ∫ p dl over the line's current segments (slidesim.loads.water_table.line_forces
            # computes the same, plus the buoyancy sum this loop does not need)
            sel = s.segments.body == s.line_index(name)
            points = np.vstack([s.segments.a[sel], s.segments.b[sel][-1:]])
            return _w.pore_pressure_resultant(points, s.t)

    from slidesim.report.le_comparison import scene_estimate  # shapely, scipy: when run

    le, le_error, le_inputs = scene_estimate(loaded, sim)
    resolved_lines = case.resolved_lines()
    lines = {name: (role, np.asarray(loaded.section.line(name).points, float))
             for name, role in case.line_roles.items()}
    case_hash = case_identity(case)
    scene = RunScene(
        sim=sim, settings=settings_from_case(loaded, checkpoint_every), lines=lines,
        domain_names=list(case.domain_materials), water=water, pore_pressure=pore_pressure,
        masks=_output_masks(triggers["masks"], _weakened_function(sim)),
        hooks=list(triggers["hooks"]),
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
    from slidesim.loads import triggers
    from slidesim.time_step import AdaptiveTimeStep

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
