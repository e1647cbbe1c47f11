"""Strength of a named line as a contact modifier: peak → residual, and slip weakening.

SPEC §3 "Line interfaces" and "Slip weakening", thesis 5.2.2 (5.1–5.4), 5.3.3 (fig. 5.8),
table 5.2. A :class:`LineStrength` is a callable ``modify(sim, contacts)`` for
``sim.contact_modifiers``; it runs after contact detection, at the beginning of every step, and
sets ``mu_s`` / ``mu_r`` of the disk–line contacts of its line:

1. **weakened** disk (slip weakening configured and the disk's displacement since the trigger
   start exceeded D_c at the beginning of some step; latched, irreversible): μ_s = μ_c;
2. otherwise, contact **with an intact bond** (``contacts.bond >= 0``; the bonds carry the line's
   cohesion, created by ``sim.create_bonds()`` where the line's σ_a > 0): the peak μ_s, μ_r of
   the interaction table;
3. otherwise (no bond, or its bond broke — irreversibly, per contact, by the engine's rupture
   criterion): the residual μ_s, μ_r; with slip weakening and an explicit μ₀, μ₀ instead of the
   residual μ_s.

So cohesion breaks per contact and irreversibly; a broken contact is purely frictional with the
residual friction. The rolling friction of a weakened contact is the residual μ_r.

Displacements are ``sim.displacement()`` (from ``sim.mark_reference()``, which the runner calls
at the trigger start), evaluated at the beginning of the step: the switch to μ_c happens at the
first step that starts with D > D_c, so the displacement at the switch exceeds D_c by less than
one step's travel.

Register with :meth:`LineStrength.attach`; ``sim.remove_disks`` (erosion) remaps the per-disk
latch through :meth:`LineStrength.remap`, as it does for every contact modifier.
"""

from __future__ import annotations

import numpy as np

from slidesim.errors import InputError
from slidesim.loads.base import OutputMask
from slidesim.state import DISK_LINE

WEAKENED = OutputMask(
    "weakened",
    frames="1 where a line's strength for this disk has dropped (bond broken or slip past D_c).",
    series="Disks for which a line has weakened.")
"""The output mask of the line strengths: the disks of :meth:`LineStrength.weakened`, OR-ed
over the lines (the run's ``frames/weakened`` and ``series/n_weakened``)."""


class LineStrength:
    """Peak/residual friction and slip weakening of the disk–line contacts of one line.

    Args:
        line: name of the line.
        residual_mu_s, residual_mu_r: friction of the contacts without an intact bond; None:
            keep the interaction table's value.
        mu_0: with slip weakening, the friction of unweakened unbonded contacts (None: the
            residual μ_s).
        mu_c: friction of weakened disks (None: no slip weakening).
        d_c: m, critical displacement D_c (thesis 5 m).
        start_time: s, weakening is only counted from this simulation time on.
    """

    def __init__(self, line: str, residual_mu_s: float | None = None,
                 residual_mu_r: float | None = None, mu_0: float | None = None,
                 mu_c: float | None = None, d_c: float = 5.0, start_time: float = 0.0):
        for label, value in (("residual_mu_s", residual_mu_s), ("residual_mu_r", residual_mu_r),
                             ("mu_0", mu_0), ("mu_c", mu_c)):
            if value is not None and not (np.isfinite(value) and value >= 0):
                raise InputError(f"line {line!r}: {label} = {value} must be a number ≥ 0")
        if not d_c > 0:
            raise InputError(f"line {line!r}: d_c = {d_c} must be > 0 m")
        self.line = line
        self.residual_mu_s = residual_mu_s
        self.residual_mu_r = residual_mu_r
        self.mu_0 = mu_0
        self.mu_c = mu_c
        self.d_c = float(d_c)
        self.start_time = float(start_time)
        self.weakened_latch = np.zeros(0, bool)
        self.switch_displacement = np.zeros(0)  # displacement when each disk weakened (NaN: not)
        self.switch_time = np.zeros(0)

    @property
    def slip_weakening(self) -> bool:
        return self.mu_c is not None

    @classmethod
    def from_case(cls, case, start_time: float = 0.0) -> list["LineStrength"]:
        """One modifier per section line with a residual or slip weakening in the case."""
        out = []
        resolved = case.resolved_lines()
        for name in case.line_roles:
            spec = case.lines.get(name)
            if spec is None:
                continue
            res = resolved[name]["residual"]
            if res["sigma_a_n_m"] > 0:
                raise InputError(f"lines.{name}.residual.sigma_a_n_m = {res['sigma_a_n_m']}: a "
                                 "residual cohesion is not supported (broken contacts are purely "
                                 "frictional, SPEC §3); set it to 0")
            sw = spec.slip_weakening
            if spec.residual is None and sw is None and spec.sigma_a_n_m == 0:
                continue
            out.append(cls(name, residual_mu_s=res["mu_s"], residual_mu_r=res["mu_r"],
                           mu_0=None if sw is None else sw.mu_0,
                           mu_c=None if sw is None else sw.mu_c,
                           d_c=5.0 if sw is None else sw.d_c_m, start_time=start_time))
        return out

    def attach(self, sim) -> "LineStrength":
        """Register as a contact modifier of ``sim``."""
        sim.line_index(self.line)  # raises on an unknown name
        sim.contact_modifiers.append(self)
        return self

    # ------------------------------------------------------------------ per disk
    def _sync(self, n: int) -> None:
        if len(self.weakened_latch) != n:
            k = min(n, len(self.weakened_latch))
            latch, disp, when = np.zeros(n, bool), np.full(n, np.nan), np.full(n, np.nan)
            latch[:k], disp[:k], when[:k] = (self.weakened_latch[:k],
                                             self.switch_displacement[:k], self.switch_time[:k])
            self.weakened_latch, self.switch_displacement, self.switch_time = latch, disp, when

    def weakened(self, sim) -> np.ndarray:
        """(n,) bool, disks whose contacts with the line use μ_c (for outputs)."""
        self._sync(sim.disks.n)
        return self.weakened_latch.copy()

    def update(self, sim) -> None:
        """Latch the disks whose displacement exceeds D_c."""
        self._sync(sim.disks.n)
        if not self.slip_weakening or sim.t < self.start_time or sim.disks.n == 0:
            return
        d = sim.displacement()
        new = (d > self.d_c) & ~self.weakened_latch
        if new.any():
            self.weakened_latch |= new
            self.switch_displacement[new] = d[new]
            self.switch_time[new] = sim.t

    # ------------------------------------------------------------------ the modifier
    def __call__(self, sim, contacts) -> None:
        self.update(sim)
        if contacts.n == 0:
            return
        body = sim.line_index(self.line)
        on_line = contacts.kind == DISK_LINE
        seg = np.where(on_line, contacts.j, 0)
        sel = on_line & (sim.segments.body[seg] == body) if sim.segments.n else on_line & False
        if not sel.any():
            return
        unbonded = sel & (contacts.bond < 0)
        unweakened_mu = self.mu_0 if (self.slip_weakening and self.mu_0 is not None) else self.residual_mu_s
        if unweakened_mu is not None:
            contacts.mu_s[unbonded] = unweakened_mu
        if self.residual_mu_r is not None:
            contacts.mu_r[unbonded] = self.residual_mu_r
        if self.slip_weakening:
            weak = sel & self.weakened_latch[contacts.i]
            contacts.mu_s[weak] = self.mu_c
            if self.residual_mu_r is not None:
                contacts.mu_r[weak] = self.residual_mu_r

    # ------------------------------------------------------------------ disk removal
    def remap(self, new_index: np.ndarray) -> None:
        if len(self.weakened_latch) == len(new_index):
            keep = new_index >= 0
            self.weakened_latch = self.weakened_latch[keep]
            self.switch_displacement = self.switch_displacement[keep]
            self.switch_time = self.switch_time[keep]


def weakened_mask(sim, strengths: list[LineStrength]) -> np.ndarray:
    """(n,) bool, disks weakened on any of the given lines."""
    mask = np.zeros(sim.disks.n, bool)
    for s in strengths:
        mask |= s.weakened(sim)
    return mask
