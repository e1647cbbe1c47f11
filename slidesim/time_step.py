"""Adaptive time steps: long steps while the scene is at rest, short ones in the avalanche.

The step is chosen before each step from the state at its start (SPEC §2; the issue's bounds):

    Δt = clamp( min( κ r_min / v_max ,  g_r Δt_prev ),  Δt_min,  Δt_max )

- **displacement bound** v_max Δt ≤ κ r_min: no disk moves more than a fraction κ of the
  smallest radius in a step, so the contact list of the step start stays valid and the overlap
  the θ-scheme leaves behind, ≈ (1 − θ) Δt v_impact ≤ (1 − θ) κ r_min, stays small (0.025 r_min
  at κ = 0.05, θ = 0.5);
- **growth bound** Δt ≤ g_r Δt_prev (g_r = 1.25): the step lengthens over a few steps, so a
  disk accelerating from rest is caught before it has moved far;
- Δt_max (``solver.adaptive.dt_max_s``) is at most the stability bound of the case,
  0.05 sqrt(r_min / g) (``slidesim.case.DT_SAFETY``), and the accelerogram's sampling
  interval when there is one; Δt_min is ``solver.dt_s``, the fixed step of a case without
  adaptation: adaptation only lengthens the steps where the displacement bound allows it, so
  in the fastest phase an adaptive run steps as the fixed one does.

The contact impulses are impulses over the step: when Δt changes, the warm start (the previous
step's impulses) is scaled by Δt_new / Δt_old so that it carries the same forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slidesim.errors import InputError

GROWTH = 1.25
"""Largest ratio of a step to the previous one."""


@dataclass(frozen=True)
class AdaptiveTimeStep:
    """Δt from the displacement bound, between ``dt_min`` and ``dt_max`` (s)."""

    dt_min: float
    dt_max: float
    displacement_fraction: float = 0.05
    growth: float = GROWTH

    def __post_init__(self):
        for name in ("dt_min", "dt_max", "displacement_fraction", "growth"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"adaptive time step: {name} = {value!r} must be a finite "
                                 "number > 0")
        if self.dt_max < self.dt_min:
            raise InputError(f"adaptive time step: dt_max {self.dt_max:g} s < dt_min "
                             f"{self.dt_min:g} s")
        if self.growth <= 1.0:
            raise InputError(f"adaptive time step: growth {self.growth:g} must be > 1")

    def choose(self, v: np.ndarray, r_min: float, dt_prev: float) -> float:
        """The next Δt (s) for disk velocities ``v`` (k, 2) m/s, after a step of ``dt_prev``."""
        v_max = float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v)))) if len(v) else 0.0
        dt = self.growth * dt_prev
        if v_max > 0.0:
            dt = min(dt, self.displacement_fraction * r_min / v_max)
        return min(max(dt, self.dt_min), self.dt_max)


def apply(sim) -> None:
    """Set ``sim.dt`` for the coming step from ``sim.time_step_control`` (no-op without one),
    scaling the warm-start impulses to the new step."""
    control = sim.time_step_control
    if control is None or sim.disks.n == 0:
        return
    new = control.choose(sim.disks.v, float(sim.disks.r.min()), sim.dt)
    if new != sim.dt:
        if sim.contacts.n:
            sim.contacts.impulse *= new / sim.dt
        sim.dt = new
