"""The lines and bonds of a slope's preparation: how much of their friction the lines use,
bonds created keeping the warm start, cemented lines made sticky and restored."""

from __future__ import annotations

import numpy as np


def line_mobilisation(sim) -> dict[str, float]:
    """|T| / (μ_s N) of every line carrying a compressive resultant N > 0 over the last step.

    T, N: :meth:`Simulation.line_resultant` (contact forces of the disks on the line, bonds
    included); μ_s: the largest μ_s of the line's interactions with the domains. 1 means the
    line's friction is fully used (a cohesionless line at its Coulomb limit); above 1 only with
    cohesion.
    """
    table = sim.table
    domains = [n for n, k in zip(table.names, table.kinds) if k == "domain"]
    out = {}
    for name in sim.lines.names:
        mu = max((table.get(name, d).mu_s for d in domains), default=0.0)
        res = sim.line_resultant(name)
        if mu > 0 and res.normal > 0:
            out[name] = float(abs(res.tangential) / (mu * res.normal))
    return out


def _domains(table) -> list[str]:
    return [n for n, k in zip(table.names, table.kinds) if k == "domain"]


def create_bonds_warm(sim) -> int:
    """``sim.create_bonds()`` keeping the contacts' warm-start impulses.

    ``create_bonds`` empties the contact list (its bond indices change), so the next step's
    Gauss–Seidel starts from zero impulses. A packing at rest on a line at its friction limit
    is not held by that first, cold-started solution (to the solver's tolerance): measured on
    quick.yaml, the slab resting on SR picks up KE 1.6e4 J in the first step and 8.5e6 J
    (max v 1.8 m/s) over the next 1.2 s, against a KE that keeps falling (63 → 6 J) with the
    warm start kept. The contacts are therefore put back, their bond indices re-attached by
    pair key (the next detection does the same).
    """
    contacts = sim.contacts
    created = sim.create_bonds()
    if contacts.n:
        bond = np.full(contacts.n, -1, np.int32)
        if sim.bonds.n:
            where = np.minimum(np.searchsorted(contacts.key, sim.bonds.key), contacts.n - 1)
            found = contacts.key[where] == sim.bonds.key
            bond[where[found]] = np.flatnonzero(found).astype(np.int32)
        contacts.bond = bond
        sim.contacts = contacts
    return created


def _create_bonds_of(sim, kind: str | None = None, lines=None) -> int:
    """:func:`create_bonds_warm` restricted to "disk_disk" or "disk_line" pairs (σ_a of the
    other pairs is set to 0 for the call and restored); None: every pair. ``lines`` (with
    "disk_line"): only these lines' bonds (None: every line)."""
    from slidesim.interactions import Interaction

    table = sim.table
    domains = _domains(table)
    if kind is None:
        others = []
    elif kind == "disk_disk":
        others = [(line, d) for line in sim.lines.names for d in domains]
    else:
        others = [(a, b) for i, a in enumerate(domains) for b in domains[i:]]
        if lines is not None:
            others += [(line, d) for line in sim.lines.names if line not in lines
                       for d in domains]
    saved = {}
    for a, b in others:
        inter = table.get(a, b)
        if inter.sigma_a > 0:
            saved[(a, b)] = inter
            table.set(a, b, Interaction(**{**inter.__dict__, "sigma_a": 0.0}))
    try:
        return create_bonds_warm(sim)
    finally:
        for (a, b), inter in saved.items():
            table.set(a, b, inter)


def _stick_lines(sim, mu_s: float) -> dict:
    """μ_s = max(μ_s, ``mu_s``) on the cemented lines (line × domain σ_a > 0); returns the
    original interactions, for :func:`_restore`."""
    from slidesim.interactions import Interaction

    table = sim.table
    original = {}
    for line in sim.lines.names:
        for domain in _domains(table):
            inter = table.get(line, domain)
            if inter.sigma_a > 0 and inter.mu_s < mu_s:
                original[(line, domain)] = inter
                table.set(line, domain, Interaction(**{**inter.__dict__, "mu_s": mu_s}))
    return original


def _restore(sim, original: dict) -> None:
    for (a, b), inter in original.items():
        sim.table.set(a, b, inter)
