"""Relaxation of a deposited slope under gravity to static equilibrium (SPEC §4, thesis 5.2).

A geometric deposit is dense but not in equilibrium. :func:`relax` steps the simulation with
plain NSCD (no damping, no bonds, the case's Δt, θ and solver) and stops at the first instant
where the **relaxation criterion** has held at every step over a window:

* every disk is slower than ``max_velocity`` (m/s), and
* the kinetic energy is below ``kinetic_energy_ratio`` × its peak since the relaxation began
  (the case's ``run.preparation.relaxation`` fields; the ratio is to the peak, so the criterion
  cannot be met before the packing has started to move: the first steps have KE = peak),

both at every step during the last ``window`` seconds of simulated time. The cap is
``max_time`` (s of simulated time): reaching it is reported as *not reached* — the report says
so, :func:`relax` warns (:class:`RelaxationWarning`), and ``raise_if_not_reached`` makes it an
error — never silently.

The report also gives KE / (W ⟨d⟩), the kinetic energy in units of the work of the total weight
W over one mean diameter, a size-independent measure of how still the packing is.

A slope whose static equilibrium relies on cemented lines (SR at 16.7° under a 21° slab: its
cohesion, table 5.2) cannot settle without bonds: it slides away. :func:`relax_slope` therefore
relaxes in two stages (docs/preparation.md):

1. **settle** — no bonds; the lines that will be cemented (line × domain σ_a > 0) get
   μ_s = max(μ_s, ``settle_line_mu_s``) (default 1.0) in place of their missing cohesion; the
   other pairs keep their parameters. Plain NSCD until the criterion.
2. **bond and equilibrate** — the case's interactions are restored, ``sim.create_bonds()``
   cements the settled contacts, and plain NSCD runs again until the same criterion: the final
   state is a static equilibrium of the real, bonded model. Bonds that break on the way are
   counted in the report (they are not re-created).

The package: :mod:`~slidesim.scene.relax.criterion` (criterion, reports),
:mod:`~slidesim.scene.relax.plain` (:func:`relax`, the packing's measures),
:mod:`~slidesim.scene.relax.lines` (line mobilisation, bonds, sticky lines),
:mod:`~slidesim.scene.relax.slope` (:func:`relax_slope`, "settle_then_bond") and
:mod:`~slidesim.scene.relax.creep` ("creep"). Every name is importable from here.
"""

from __future__ import annotations

from slidesim.scene.relax.creep import (CREEP_HOLD_MARGIN, CREEP_PRE_SETTLE_S, CREEP_RAMP_CAP,
                                        CREEP_RAMP_S, CREEP_SPEED_FACTOR, CREEP_STALL_PROGRESS,
                                        CREEP_STALL_RAMPS, RampProgress, _ramp_line_friction,
                                        _relax_creep)
from slidesim.scene.relax.criterion import (DEFAULT_WINDOW_S, MIN_WINDOW_STEPS,
                                            RelaxationCriterion, RelaxationNotReachedError,
                                            RelaxationReport, RelaxationWarning,
                                            SlopeRelaxation)
from slidesim.scene.relax.lines import (_create_bonds_of, _domains, _restore, _stick_lines,
                                        create_bonds_warm, line_mobilisation)
from slidesim.scene.relax.plain import (_info, _weight_diameter, bond_counts,
                                        packing_solid_fraction, relax)
from slidesim.scene.relax.slope import METHODS, SETTLE_LINE_MU_S, _relax_slope, relax_slope

__all__ = [
    "CREEP_HOLD_MARGIN", "CREEP_PRE_SETTLE_S", "CREEP_RAMP_CAP", "CREEP_RAMP_S",
    "CREEP_SPEED_FACTOR", "CREEP_STALL_PROGRESS", "CREEP_STALL_RAMPS", "DEFAULT_WINDOW_S",
    "METHODS", "MIN_WINDOW_STEPS", "RampProgress", "RelaxationCriterion",
    "RelaxationNotReachedError", "RelaxationReport", "RelaxationWarning", "SETTLE_LINE_MU_S",
    "SlopeRelaxation", "bond_counts", "create_bonds_warm", "line_mobilisation",
    "packing_solid_fraction", "relax", "relax_slope",
]
_PRIVATE = (_ramp_line_friction, _relax_creep, _create_bonds_of, _domains, _restore,
            _stick_lines, _info, _weight_diameter, _relax_slope)
"""The private helpers, re-exported where code written against the single module finds them."""
