"""The "creep" preparation of a slope: the slab cemented, its lines' friction ramped down while it
creeps onto what holds it, then its lines cemented at rest (docs/preparation.md)."""

from __future__ import annotations

import dataclasses
import math
import time
import warnings

import numpy as np

from slidesim.scene.relax.criterion import (RelaxationCriterion, RelaxationWarning,
                                            SlopeRelaxation)
from slidesim.scene.relax.lines import (_create_bonds_of, _restore, _stick_lines,
                                        line_mobilisation)
from slidesim.scene.relax.plain import bond_counts, relax
from slidesim.solver_settings import VELOCITY_MEASURES

CREEP_SPEED_FACTOR = 0.25
"""Default creep speed of :func:`relax_slope` "creep": this × the criterion's max_velocity
(mean disk speed; quick.yaml: 0.005 m/s gives SR at 0.995 of μN', 0.02 m/s at 0.986)."""
CREEP_PRE_SETTLE_S = 4.0
"""s, the sticky settle before the slab is cemented ("creep", as used by prepare): the deposit's
collapse (KE peak at ≈ 0.8 s in quick.yaml, ≈ 0.35 s in full.yaml) is over, and bonds created
then survive it (bonded on the deposit itself, 2 338 of quick.yaml's 2 778 slab bonds break)."""
PRE_SETTLE_STOPPING = {"measure": "rms_velocity_change", "tolerance": 1e-5,
                       "relative_tolerance": 1e-3, "min_sweeps": 2, "max_sweeps": 1000}
"""The stopping rule of the pre-settle when the scene's own rule is a velocity measure: the
quadratic mean of the velocity corrections, 1e-5 m/s or 1e-3 of the fastest disk. The
pre-settle is the deposit's collapse under sticky lines, a packing generator like the
deposition: nothing of it is read, and the ramp, the creep and the equilibration that follow,
under the scene's own rule, bring the slab to its equilibrium. Under the largest correction
(``max_velocity_change``) the collapse's flickering contacts cost most of the preparation:
medium.yaml, 1e-4 m/s, > 350 s of CPU for the pre-settle against 44 s under this rule
(docs/engine.md, "The largest correction, and a slab of 6 000 disks"). A scene under a
dimensionless measure (with its floor of sweeps) keeps its own rule throughout."""
CREEP_RAMP_S = 4.0
"""s, the time over which the lines' μ_s would return to their own values at creep speed."""
CREEP_RAMP_CAP = 20
"""The ramp gives up after this many × ``ramp_s`` of simulated time with the lines' μ_s still
above their own (the slab keeps creeping: it has no frictional equilibrium on its lines)."""
CREEP_STALL_RAMPS = 2
"""The ramp is also stalled once its progress f (0 at the start values, 1 at the lines' own)
has not risen ``CREEP_STALL_PROGRESS`` above its best for this many × ``ramp_s``: it advances at
less than ``CREEP_STALL_PROGRESS`` / ``CREEP_STALL_RAMPS`` (1/20) of its own rate, or dithers
(full.yaml at 160 sweeps a step: f 0.63–0.66 from ≈ 6 s into the ramp on; at 80 sweeps a step
it slowed down: 0.54 to 0.68 from 6 to 10.6 s into the ramp, a rate of 0.24 per 2 ramp_s, and
it was still above the lines' own values at the 80 s cap)."""
CREEP_STALL_PROGRESS = 0.1
"""Progress of f (fraction of the ramp's range) that counts as the ramp still advancing."""
CREEP_HOLD_MARGIN = 0.1
"""On a stalled ramp, the lines are held this fraction of the ramp's range stickier than the
least sticky μ_s of its last ``ramp_s`` while the slab comes to rest and is cemented."""


class RampProgress:
    """Whether the creep ramp of :func:`_ramp_line_friction` has stalled, from its progress f.

    ``stalled(f)`` is called once per step with the step's f (0: the start values, 1: the
    lines' own; ``n_full`` steps make a whole ramp). Stalled, while f < 1:

    * **plateau** — f once advanced (by ``CREEP_STALL_PROGRESS``) and has not risen
      ``CREEP_STALL_PROGRESS`` above its best for ``CREEP_STALL_RAMPS`` × ``n_full`` steps: it
      dithers (a slab that keeps creeping at that friction). A slab still settling at the
      ramp's start holds f at 0 without a plateau;
    * **cap** — ``CREEP_RAMP_CAP`` × ``n_full`` steps in all.
    """

    def __init__(self, n_full: int):
        self.n_full = int(n_full)
        self.steps = 0
        self.best = 0.0          # highest f that counted as progress
        self.best_step = -1      # its step (-1: no progress yet)

    def stalled(self, f: float) -> bool:
        self.steps += 1
        if f >= self.best + CREEP_STALL_PROGRESS:
            self.best, self.best_step = f, self.steps
        if f >= 1.0:
            return False
        plateau = (self.best_step >= 0
                   and self.steps - self.best_step >= CREEP_STALL_RAMPS * self.n_full)
        return plateau or self.steps >= CREEP_RAMP_CAP * self.n_full


def _ramp_line_friction(sim, original: dict, ramp_s: float, notify,
                        creep_speed: float) -> tuple[float, dict]:
    """Bring the stuck lines' μ_s back down to ``original`` while the slab creeps; returns the
    peak KE and, if the ramp stalled, the μ_s to hold each line at (else {}). The lines' μ_s
    starts at the friction each line uses now (|T|/N, at least its own μ_s) and moves toward
    its own value by (start − own) Δt / ``ramp_s`` per step while the mean disk speed is below
    ``creep_speed`` (m/s), and back up by the same amount while it is above (never above the
    start), until every line is at its own μ_s; then they are restored.

    Why: a slab released at once slides, hits its buttress and stops by impact. The impact
    loads the buttress more than the statics need, and the (statically indeterminate) rigid
    packing keeps that share, leaving the line below its friction limit (quick.yaml: SR at
    0.90 of μN'). Lowered slowly, with the slab held to a creep, the friction lets it arrive on
    its buttress at rest, and every further decrease of μ_s is taken up by the buttress with the
    line at its new limit.

    Stall: a slab that has no frictional equilibrium at its lines' own μ_s (full.yaml: limit
    equilibrium without SR's cohesion gives FS = 1.0002) keeps creeping and the ramp dithers
    above the lines' values. Once f has not risen ``CREEP_STALL_PROGRESS`` above its best for
    ``CREEP_STALL_RAMPS`` × ``ramp_s`` (a plateau), or after ``CREEP_RAMP_CAP`` × ``ramp_s`` in
    all, the ramp stops and returns the hold values: the least sticky μ_s of the last
    ``ramp_s``, ``CREEP_HOLD_MARGIN`` of the range stickier (the slab then comes to rest, and the lines' cohesion takes up the rest
    once they are cemented: the slab was cemented at rest at the lowest friction it stood on).
    A stall is also what too few Gauss–Seidel sweeps per step give: the under-solved slab
    creeps at any friction (medium.yaml at two sweeps a step stalls at μ_SR 0.330, at 40 it
    does not stall; ``solver.min_sweeps``, docs/engine.md "Sweeps in quasi-static packings").
    """
    from slidesim.interactions import Interaction

    table = sim.table
    start = {}
    for (line, domain), inter in original.items():
        res = sim.line_resultant(line)
        demand = abs(res.tangential) / res.normal if res.normal > 0 else inter.mu_s
        start[(line, domain)] = min(table.get(line, domain).mu_s, max(demand, inter.mu_s))
    n_full = max(1, int(math.ceil(ramp_s / sim.dt - 1e-9)))
    f = 0.0        # 0: start values, 1: the lines' own
    recent = np.zeros(n_full)      # f over the last n_full steps (a ring)
    progress = RampProgress(n_full)
    peak = 0.0
    steps = 0
    t0 = time.perf_counter()
    try:
        while f < 1.0:
            speed = float(np.mean(np.linalg.norm(sim.disks.v, axis=1)))
            f = min(1.0, f + 1.0 / n_full) if speed < creep_speed else max(0.0, f - 1.0 / n_full)
            recent[steps % n_full] = f
            for key, inter in original.items():
                mu = start[key] + f * (inter.mu_s - start[key])
                table.set(*key, Interaction(**{**inter.__dict__, "mu_s": mu}))
            stats = sim.step()
            steps += 1
            peak = max(peak, stats.kinetic_energy)
            stalled = progress.stalled(f)
            if steps % 50 == 0 or f >= 1.0 or stalled:
                notify("relax", {"stage": "ramp", "t": sim.t, "steps": steps,
                                 "kinetic_energy": stats.kinetic_energy, "ke_ratio": f,
                                 "max_velocity": stats.max_velocity, "sweeps": stats.sweeps,
                                 "quiet_s": 0.0, "wall_s": time.perf_counter() - t0})
            if stalled:
                hold = max(0.0, float(recent.min()) - CREEP_HOLD_MARGIN)
                return peak, {key: start[key] + hold * (inter.mu_s - start[key])
                              for key, inter in original.items()}
    finally:
        _restore(sim, original)
    return peak, {}


def _relax_creep(sim, criterion, equilibrate, progress, raise_if_not_reached, pre_settle_s,
                 settle_line_mu_s, ramp_s, creep_speed, cement_lines=None):
    from slidesim.interactions import Interaction

    notify = progress or (lambda stage, info: None)
    if pre_settle_s > 0:
        pre = RelaxationCriterion(criterion.max_velocity, criterion.kinetic_energy_ratio,
                                  pre_settle_s, criterion.window)
        raised = _stick_lines(sim, settle_line_mu_s) if settle_line_mu_s else {}
        own = sim.solver
        if own.measure in VELOCITY_MEASURES:
            sim.solver = dataclasses.replace(own, **PRE_SETTLE_STOPPING)
        try:
            with warnings.catch_warnings():   # a fixed duration, not a relaxation: no warning
                warnings.simplefilter("ignore", RelaxationWarning)
                relax(sim, pre, measure_solid_fraction=False,
                      progress=lambda info: notify("relax", {"stage": "pre_settle", **info}))
        except BaseException:
            _restore(sim, raised)
            raise
        finally:
            sim.solver = own
    else:
        raised = {}
    pre_time = sim.t
    created = _create_bonds_of(sim, "disk_disk")
    notify("bonds", {"n_bonds": created, "by_kind": bond_counts(sim), "stage": "slab"})
    before = sim.bonds.n
    ramp_peak, hold = (_ramp_line_friction(sim, raised, ramp_s, notify, creep_speed)
                       if raised else (0.0, {}))
    for key, mu in hold.items():          # stalled: rest at the hold friction
        sim.table.set(*key, Interaction(**{**raised[key].__dict__, "mu_s": mu}))
    try:
        settle = relax(sim, criterion, reference_peak=ramp_peak,
                       progress=lambda info: notify("relax", {"stage": "creep", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken = before - sim.bonds.n
        mobilisation = {"settle": line_mobilisation(sim)}
        n_line = _create_bonds_of(sim, "disk_line", cement_lines)
    finally:
        _restore(sim, {key: raised[key] for key in hold})
    cemented_at = {}
    for (line, _), mu in hold.items():
        cemented_at[line] = max(cemented_at.get(line, 0.0), float(mu))
    created += n_line
    created_by_kind = bond_counts(sim)
    created_by_kind["disk_disk"] += broken      # created, whether intact now or not
    notify("bonds", {"n_bonds": n_line, "by_kind": bond_counts(sim), "stage": "lines"})
    report = None
    if equilibrate:
        before = sim.bonds.n
        report = relax(sim, criterion, reference_peak=settle.peak_kinetic_energy_j,
                       progress=lambda info: notify("relax", {"stage": "equilibrate", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken += before - sim.bonds.n
        mobilisation["equilibrate"] = line_mobilisation(sim)
    return SlopeRelaxation(settle, report, created, broken, {}, created_by_kind,
                           bond_counts(sim), "creep", float(pre_time), mobilisation, cemented_at)
