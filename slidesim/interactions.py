"""The per-pair interaction table over groups (domains or lines) × (domains or lines).

Every disk belongs to a domain group and every line body to a line group; a contact takes its
parameters from the entry of its two groups (SPEC §3 "Interaction parameters are given by a
table"). The table is symmetric: entry (a, b) is entry (b, a).

A pair not set explicitly takes (docs/api.md, "The interaction table"):

- two different domains: :func:`mix_domains` of the two domains' own laws, the single mixing
  rule (each parameter the smaller of the two, σ_a = 0; SPEC §3);
- a line with a domain: the line's own law (the keywords of ``Simulation.add_line``), else the
  table's default;
- anything else: the table's default.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Interaction:
    """Contact law parameters of one pair of groups.

    Attributes:
        mu_s: sliding friction coefficient μ_s ≥ 0 (2.41).
        mu_r: rolling friction coefficient μ_r ≥ 0 (2.64), dimensionless.
        sigma_a: adhesion σ_a ≥ 0, N/m; a bond's tensile threshold is f_a = σ_a ℓ (2.69).
        delta_cre: bond creation gap, in units of ℓ (bonds form where gap < δ_cre ℓ).
        eps_n, eps_t: rupture ellipse semi-axes, in units of ℓ (fig. 2.17).
        restitution_n, restitution_t, restitution_w: ρ_n, ρ_t, ρ_w ∈ [0, 1] (2.39, 2.65);
            geomaterials use 0.
    """

    mu_s: float = 0.5
    mu_r: float = 0.0
    sigma_a: float = 0.0
    delta_cre: float = 0.02
    eps_n: float = 0.02
    eps_t: float = 0.02
    restitution_n: float = 0.0
    restitution_t: float = 0.0
    restitution_w: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"interaction {f.name} = {value!r}: must be a finite number ≥ 0")
        for name in ("restitution_n", "restitution_t", "restitution_w"):
            if getattr(self, name) > 1:
                raise ValueError(f"interaction {name} = {getattr(self, name)}: must be in [0, 1]")
        if self.sigma_a > 0 and (self.eps_n <= 0 or self.eps_t <= 0):
            raise ValueError("interaction eps_n and eps_t must be > 0 for a bonded pair")


PARAMETERS = tuple(f.name for f in fields(Interaction))


def mix_domains(a: Interaction, b: Interaction) -> Interaction:
    """The law of a contact between two different domains from their own laws ``a`` and ``b``:
    every parameter the smaller of the two, and no cement (σ_a = 0, SPEC §3).

    The minimum is symmetric and is the rule of the common DEM codes (YADE's
    ``Ip2_FrictMat_FrictMat_FrictPhys`` takes the smaller friction angle, PFC the smaller
    friction coefficient): an interface between two materials slides as easily as the weaker
    of them, so it is never stronger than either layer. Case files use the same rule
    (:meth:`slidesim.case.Case.interaction_table`).
    """
    values = {name: min(getattr(a, name), getattr(b, name)) for name in PARAMETERS}
    return Interaction(**{**values, "sigma_a": 0.0})


class InteractionTable:
    """Symmetric table of :class:`Interaction` over named groups, stored as (G, G) arrays."""

    def __init__(self, default: Interaction | None = None):
        self.default = default or Interaction()
        self.names: list[str] = []
        self.kinds: list[str] = []  # "domain" or "line"
        self._explicit: dict[tuple[int, int], Interaction] = {}
        self._arrays: dict[str, np.ndarray] | None = None

    def add_group(self, name: str, kind: str) -> int:
        if name in self.names:
            raise ValueError(f"group name {name!r} is already used (by a {self.kinds[self.names.index(name)]})")
        self.names.append(name)
        self.kinds.append(kind)
        self._arrays = None
        return len(self.names) - 1

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"unknown domain or line {name!r}; known: {', '.join(self.names) or 'none'}") from None

    def set(self, a: str, b: str, interaction: Interaction) -> None:
        ia, ib = self.index(a), self.index(b)
        self._explicit[(min(ia, ib), max(ia, ib))] = interaction
        self._arrays = None

    def get(self, a: str, b: str) -> Interaction:
        ia, ib = self.index(a), self.index(b)
        return self._lookup(ia, ib)

    def remove_group(self, name: str) -> int:
        """Remove a group and its entries; the groups after it move down by one. Returns the
        removed group's index (the caller renumbers the bodies that refer to groups)."""
        g = self.index(name)
        del self.names[g]
        del self.kinds[g]

        def moved(k: int) -> int:
            return k - 1 if k > g else k

        self._explicit = {(moved(a), moved(b)): entry for (a, b), entry in self._explicit.items()
                          if g not in (a, b)}
        self._arrays = None
        return g

    def _own(self, g: int) -> Interaction:
        return self._explicit.get((g, g), self.default)

    def _lookup(self, ia: int, ib: int) -> Interaction:
        explicit = self._explicit.get((min(ia, ib), max(ia, ib)))
        if explicit is not None:
            return explicit
        kinds = {self.kinds[ia], self.kinds[ib]}
        if ia != ib and kinds == {"domain"}:
            return mix_domains(self._own(ia), self._own(ib))
        if kinds == {"domain", "line"}:
            return self._own(ib if self.kinds[ib] == "line" else ia)
        return self.default

    def arrays(self) -> dict[str, np.ndarray]:
        """Parameter name → (G, G) float array (cached until the table changes)."""
        if self._arrays is None:
            g = len(self.names)
            out = {name: np.empty((g, g)) for name in PARAMETERS}
            for ia in range(g):
                for ib in range(g):
                    entry = self._lookup(ia, ib)
                    for name in PARAMETERS:
                        out[name][ia, ib] = getattr(entry, name)
            self._arrays = out
        return self._arrays
