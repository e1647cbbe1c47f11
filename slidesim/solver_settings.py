"""The contact solver's settings (SPEC §2 "Solver"): method, acceleration, stopping rule.

Checked where they enter; the case files' defaults per measure are
:data:`slidesim.case.settings.STOPPING_DEFAULTS`. Imported by :mod:`slidesim.simulation`,
which re-exports :class:`SolverSettings`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from slidesim.engine.nlgs import MEASURES
from slidesim.errors import InputError

VELOCITY_MEASURES = ("max_velocity_change", "rms_velocity_change")
"""Measures in m/s, whose tolerance may be relative to the scene's speed."""
METHODS = ("gauss_seidel", "coloured_gauss_seidel", "domain_gauss_seidel", "mprgp")
"""Contact solvers by the name used in SolverSettings and case files."""
ACCELERATIONS = ("none", "anderson")
"""Accelerations of the Gauss–Seidel sweeps."""


@dataclass(frozen=True)
class SolverSettings:
    """Nonlinear Gauss–Seidel settings (SPEC §2).

    Attributes:
        tolerance: stop when the convergence measure falls below it.
        relative_tolerance: with a measure in m/s, stop below max(tolerance, ρ V) instead, V
            the largest disk speed at the start of the step (m/s); 0: tolerance alone.
        max_sweeps: at most this many sweeps per step; reaching it without convergence is
            counted (``Simulation.nonconverged_steps``) and warned about, or raised when
            ``on_nonconvergence == "raise"``.
        min_sweeps: at least this many sweeps.
        measure: "mean_impulse_change" (Σ|Δr|/Σ|r| over a sweep, r = (N, T, S/ℓ); default) or
            "sum_normal" (the thesis' relative change of ΣN between sweeps, 2.45) or
            "max_velocity_change" (the largest change of a contact's relative velocity in a
            sweep; ``tolerance`` is then in m/s) or "rms_velocity_change" (their quadratic
            mean over the active contacts, m/s).
        symmetric: alternate forward and backward sweeps (still deterministic).
        relaxation: ω of projected successive over-relaxation, 0 < ω < 2; each local
            correction is scaled by ω before its projection (1: plain Gauss–Seidel).
        stall_sweeps: stop a step's sweeps when a window of this many made less than 10 %
            progress on the measure (the step is not converged and counted as such; the plain
            Gauss–Seidel methods: Anderson has its own restart, mprgp ignores it); 0: sweep on
            to ``max_sweeps``.
        on_nonconvergence: "record" or "raise".
        method: "gauss_seidel" (nonlinear Gauss–Seidel, :mod:`slidesim.engine.nlgs`; the
            reference; serial, in contact order), "coloured_gauss_seidel" (the same sweeps
            over graph-coloured contacts on all cores, :mod:`slidesim.engine.coloured_gs`;
            bit-identical for any thread count), "domain_gauss_seidel" (the serial sweep in
            an order of two slabs of disks and their interface, the slabs on two cores,
            :mod:`slidesim.engine.domain_gs`; bit-identical for any thread count) or "mprgp" (projected conjugate gradient on
            all cores, :mod:`slidesim.engine.mprgp`). With "mprgp" the measure must be
            "max_velocity_change" (its residual is the largest violation of a contact law, in
            m/s), ``max_sweeps`` bounds the products W·p and ``symmetric``/``relaxation``/
            ``min_sweeps`` do not apply.
        acceleration: "none" or "anderson" (Gauss–Seidel methods only): the sweeps are
            combined by Anderson extrapolation (:mod:`slidesim.engine.anderson`); same local
            laws, same measure and stopping rule.
    """

    tolerance: float = 1e-4
    relative_tolerance: float = 0.0
    max_sweeps: int = 1000
    min_sweeps: int = 2
    measure: str = "mean_impulse_change"
    symmetric: bool = False
    relaxation: float = 1.0
    stall_sweeps: int = 0
    on_nonconvergence: str = "record"
    method: str = "gauss_seidel"
    acceleration: str = "none"

    def __post_init__(self):
        if not (0 < self.tolerance < math.inf):
            raise InputError(f"solver.tolerance = {self.tolerance}: must be a finite number > 0 "
                             "(e.g. 1e-4)")
        if not (0.0 <= self.relative_tolerance < 1.0):
            raise InputError(f"solver.relative_tolerance = {self.relative_tolerance}: must be "
                             "in [0, 1) (a fraction of the largest disk speed, e.g. 1e-3)")
        if self.relative_tolerance > 0.0 and self.measure not in VELOCITY_MEASURES:
            raise InputError("solver.relative_tolerance applies to a measure in m/s: set "
                             f"solver.measure to one of {list(VELOCITY_MEASURES)} or "
                             "relative_tolerance to 0")
        if self.stall_sweeps < 0:
            raise InputError(f"solver.stall_sweeps = {self.stall_sweeps}: must be ≥ 0 (0: off)")
        if self.max_sweeps < 1 or self.min_sweeps < 1 or self.min_sweeps > self.max_sweeps:
            raise InputError("solver: need 1 ≤ min_sweeps ≤ max_sweeps")
        if self.measure not in MEASURES:
            raise InputError(f"solver.measure = {self.measure!r}: use one of {sorted(MEASURES)}")
        if not (0.0 < self.relaxation < 2.0):
            raise InputError(f"solver.relaxation = {self.relaxation}: must be in (0, 2) "
                             "(1: plain Gauss–Seidel)")
        if self.method not in METHODS:
            raise InputError(f"solver.method = {self.method!r}: use one of {list(METHODS)}")
        if self.method == "mprgp" and self.measure != "max_velocity_change":
            raise InputError("solver.method = 'mprgp' stops on the largest contact-law "
                             "violation in m/s: set solver.measure (case files: "
                             "solver.convergence) to 'max_velocity_change'")
        if self.acceleration not in ACCELERATIONS:
            raise InputError(f"solver.acceleration = {self.acceleration!r}: use one of "
                             f"{list(ACCELERATIONS)}")
        if self.acceleration != "none" and self.method == "mprgp":
            raise InputError("solver.acceleration applies to the Gauss–Seidel methods; "
                             "mprgp is a conjugate gradient already: set acceleration 'none'")
        if self.on_nonconvergence not in ("record", "raise"):
            raise InputError("solver.on_nonconvergence: use 'record' or 'raise'")
