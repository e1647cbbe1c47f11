"""From a case and a deposited packing to a :class:`~slidesim.simulation.Simulation` (SPEC §4, §6).

The mapping (docs/preparation.md):

* one **domain group** per section domain, in section order (group k = domain k of the
  packing), with its material's μ_s, μ_r, σ_a, δ_cre, ε_n, ε_t (restitution 0: geomaterials);
* one **line body** per section line (its polyline), after the domains;
* the **pairwise interactions** of :meth:`slidesim.case.Case.interaction_table`, every pair set
  explicitly: a domain with itself its material; two different domains σ_a = 0 by default
  (SPEC §3) and the bond parameters of the first domain's material (unused while σ_a = 0); a
  line with a domain the line's intact (peak) μ_s, μ_r, σ_a and its ``bond`` parameters;
* the **disks** of the packing with their material's density;
* Δt, θ and the Gauss–Seidel settings of the case's ``solver`` section; gravity (0, −g) m/s² (:data:`slidesim.loads.base.DOWNWARD_GRAVITY`).

No bond is created here: bonds are cemented after the relaxation (:mod:`slidesim.scene.relax`).
"""

from __future__ import annotations

import numpy as np

from slidesim.interactions import Interaction
from slidesim.loads.base import DOWNWARD_GRAVITY
from slidesim.simulation import Simulation, SolverSettings

GRAVITY = DOWNWARD_GRAVITY
"""m/s², the gravity of a slope scene."""


def solver_settings(case) -> SolverSettings:
    """The Gauss–Seidel settings of ``case.solver``."""
    s = case.solver
    return SolverSettings(tolerance=s.tolerance, relative_tolerance=s.relative_tolerance,
                          max_sweeps=s.max_sweeps,
                          min_sweeps=s.min_sweeps, measure=s.convergence, method=s.method,
                          acceleration=s.acceleration, stall_sweeps=s.stall_sweeps)


def _bond_params(bond) -> dict[str, float]:
    return {"delta_cre": bond.delta_cre, "eps_n": bond.eps_n, "eps_t": bond.eps_t}


def interactions(case) -> dict[tuple[str, str], Interaction]:
    """Every (domain × domain, line × domain) pair of ``case`` as an :class:`Interaction`."""
    materials = {d: case.materials[m] for d, m in case.domain_materials.items()}
    lines = case.lines
    out: dict[tuple[str, str], Interaction] = {}
    for (a, b), p in case.interaction_table().items():
        if a in materials:
            bond = materials[a].bond
        else:  # a line with a domain: the line's bond parameters
            spec = lines.get(a)
            bond = spec.bond if spec is not None else None
        params = {"mu_s": p["mu_s"], "mu_r": p["mu_r"], "sigma_a": p["sigma_a_n_m"]}
        if bond is not None:
            params.update(_bond_params(bond))
        out[(a, b)] = Interaction(**params)
    return out


def build_simulation(case, section, packing, dt: float | None = None) -> Simulation:
    """The simulation of ``case`` and its cross-section ``section`` (the lines' polylines, m)
    holding the disks of ``packing`` (no bonds yet).

    ``packing.domain_names`` must be the section's domains in section order (as
    :func:`slidesim.scene.deposition.deposit` returns them). ``dt`` overrides ``solver.dt_s``
    (s); by default the case's Δt.
    """
    names = list(case.domain_materials)
    if list(packing.domain_names) != names:
        raise ValueError(f"packing domains {list(packing.domain_names)} differ from the case's "
                         f"domains {names} (section order)")
    sim = Simulation(dt=case.solver.dt_s if dt is None else dt, theta=case.solver.theta,
                     solver=solver_settings(case), gravity=GRAVITY)
    for name in names:
        sim.add_domain(name)
    for line in section.lines:
        sim.add_line(line.name, line.points)
    for (a, b), inter in interactions(case).items():
        sim.set_interaction(a, b, inter)
    domain = np.asarray(packing.domain)
    for k, name in enumerate(names):
        sel = domain == k
        if np.any(sel):
            density = case.materials[case.domain_materials[name]].density_kg_m3
            sim.add_disks(name, packing.x[sel], packing.r[sel], density=density)
    return sim


def disk_order(packing) -> np.ndarray:
    """Index of each simulation disk in ``packing`` (disks are added domain by domain)."""
    domain = np.asarray(packing.domain)
    return np.concatenate([np.flatnonzero(domain == k) for k in range(len(packing.domain_names))])
