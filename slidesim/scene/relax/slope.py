"""Relaxation of a deposited slope to a cemented static equilibrium: :func:`relax_slope`, by
"settle_then_bond" (here) or "creep" (:mod:`slidesim.scene.relax.creep`)."""

from __future__ import annotations

from typing import Callable

from slidesim.scene.relax.creep import CREEP_SPEED_FACTOR, _relax_creep
from slidesim.scene.relax.criterion import RelaxationCriterion, SlopeRelaxation
from slidesim.scene.relax.lines import _domains, create_bonds_warm, line_mobilisation
from slidesim.scene.relax.plain import bond_counts, relax

SETTLE_LINE_MU_S = 1.0
"""μ_s of the cemented lines (σ_a > 0) during the settling stage of the "settle_then_bond"
method of :func:`relax_slope`."""

METHODS = ("creep", "settle_then_bond")
"""The preparation orders of :func:`relax_slope` (docs/preparation.md)."""


def relax_slope(sim, criterion: RelaxationCriterion, settle_line_mu_s: float = SETTLE_LINE_MU_S,
                equilibrate: bool = True,
                progress: Callable[[str, dict], None] | None = None,
                raise_if_not_reached: bool = False, dt: float | None = None,
                method: str = "settle_then_bond", pre_settle_s: float = 0.0,
                ramp_s: float = 0.0, creep_speed: float | None = None,
                cement_lines=None) -> SlopeRelaxation:
    """Relax a deposited slope to a cemented static equilibrium (docs/preparation.md).

    ``sim`` as built by :func:`slidesim.scene.build.build_simulation` (no bonds yet). The
    cemented lines are the line groups whose interaction with some domain has σ_a > 0.

    ``method`` "settle_then_bond": settle without bonds, the cemented lines sticky
    (μ_s = max(μ_s, ``settle_line_mu_s``)); restore, ``sim.create_bonds()``, and
    (``equilibrate``) relax the bonded scene again.

    ``method`` "creep" (the slab creeps down its lines until it is held, then its lines are
    cemented at rest): optionally ``pre_settle_s`` s of plain NSCD without bonds; the
    disk–disk bonds within domains (the cemented slab); relaxation with the true parameters and
    no disk–line bond (the lines at their friction limit wherever the slab slid); at rest, the
    disk–line bonds of the cemented lines; (``equilibrate``) a final equilibrium check, judged
    against the peak KE of the creep stage.

    ``progress(stage, info)``: stage "relax" (``info["stage"]`` "pre_settle", "settle", "creep" or
    "equilibrate", plus the dict of :func:`relax`) or "bonds". Each relaxation stage has the
    whole ``criterion`` (its own max_time). Not reaching it warns (or raises) as :func:`relax`.
    ``dt`` (s): relax every stage with this time step instead of ``sim.dt``; ``sim.dt`` is
    restored at the end and the contact impulses (the warm start) are rescaled to it.
    ``cement_lines`` ("creep"): the lines whose disk–line bonds form at rest (None: every
    cemented line); the others start at their residual, friction-only strength.
    """
    if method not in METHODS:
        raise ValueError(f"relaxation method {method!r}: one of {', '.join(METHODS)}")
    if not pre_settle_s >= 0:
        raise ValueError(f"pre_settle_s = {pre_settle_s}: must be >= 0 s")
    run_dt = sim.dt
    if dt is not None:
        if not dt > 0:
            raise ValueError(f"relaxation dt = {dt}: must be > 0 s")
        sim.dt = float(dt)
    try:
        if method == "creep":
            return _relax_creep(sim, criterion, equilibrate, progress, raise_if_not_reached,
                                pre_settle_s, settle_line_mu_s, ramp_s,
                                creep_speed if creep_speed is not None
                                else CREEP_SPEED_FACTOR * criterion.max_velocity, cement_lines)
        return _relax_slope(sim, criterion, settle_line_mu_s, equilibrate, progress,
                            raise_if_not_reached)
    finally:
        if sim.dt != run_dt:
            sim.contacts.impulse *= run_dt / sim.dt
            sim.dt = run_dt


def _relax_slope(sim, criterion, settle_line_mu_s, equilibrate, progress, raise_if_not_reached):
    from slidesim.interactions import Interaction

    notify = progress or (lambda stage, info: None)
    table = sim.table
    original = {}
    raised: dict[str, float] = {}
    domains = _domains(table)
    for line in sim.lines.names:
        for domain in domains:
            inter = table.get(line, domain)
            if inter.sigma_a > 0 and inter.mu_s < settle_line_mu_s:
                original[(line, domain)] = inter
                table.set(line, domain, Interaction(**{**inter.__dict__, "mu_s": settle_line_mu_s}))
                raised[line] = settle_line_mu_s
    try:
        settle = relax(sim, criterion,
                       progress=lambda info: notify("relax", {"stage": "settle", **info}),
                       raise_if_not_reached=raise_if_not_reached)
    finally:
        for (line, domain), inter in original.items():
            table.set(line, domain, inter)
    mobilisation = {"settle": line_mobilisation(sim)}
    created = create_bonds_warm(sim)
    created_by_kind = bond_counts(sim)
    notify("bonds", {"n_bonds": created, "by_kind": created_by_kind})
    report = None
    broken = 0
    if equilibrate:
        before = sim.bonds.n
        report = relax(sim, criterion,
                       progress=lambda info: notify("relax", {"stage": "equilibrate", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken = before - sim.bonds.n
        mobilisation["equilibrate"] = line_mobilisation(sim)
    return SlopeRelaxation(settle, report, created, broken, raised, created_by_kind,
                           bond_counts(sim), "settle_then_bond", 0.0, mobilisation)
