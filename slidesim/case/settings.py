"""Solver and run settings: time stepping, the Gauss–Seidel solver, the preparation (deposition,
relaxation), the end of the run."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from slidesim.case.base import _Strict
from slidesim.strict_types import Flag, Integer, Number

VELOCITY_MEASURES = ("max_velocity_change", "rms_velocity_change")
"""The measures in m/s: :data:`slidesim.solver_settings.VELOCITY_MEASURES`, not imported so that
the case layer loads without the numba engine (``slidesim --help``); a test checks they agree."""

STOPPING_DEFAULTS = {
    "max_velocity_change": {"tolerance": 1e-4, "relative_tolerance": 1e-2, "max_sweeps": 1000},
    "rms_velocity_change": {"tolerance": 1e-5, "relative_tolerance": 1e-3, "max_sweeps": 1000},
    "mean_impulse_change": {"tolerance": 1e-3, "relative_tolerance": 0.0, "max_sweeps": 200},
    "sum_normal": {"tolerance": 1e-3, "relative_tolerance": 0.0, "max_sweeps": 200},
}
"""The stopping rule's defaults per convergence measure. The default measure's (the largest
velocity correction 1e-4 m/s, or 1e-2 of the fastest disk's speed, at most 1 000 sweeps) are
those the speed-against-error studies chose: it holds quick.yaml's failure and avalanche within
the tight reference's intervals (docs/benchmarks.md, "Stopping rules on the reference case")
and prepares medium.yaml's 6 000-disk slab at its friction limit, where the quadratic mean
stalls (docs/engine.md, "The largest correction, and a slab of 6 000 disks"). The quadratic
mean's (1e-5 m/s, relative 1e-3) are those of the first study, the default until it failed on
medium.yaml; the dimensionless measures' are the earlier defaults, kept for files that name
their measure."""

DT_SAFETY = 0.05
"""Δt criterion: dt ≤ DT_SAFETY·sqrt(r_min/g), i.e. g·dt² ≤ 0.0025·r_min over one step."""


class AdaptiveStepSpec(_Strict):
    """Adaptive Δt of the run (docs/engine.md, "Adaptive time steps"): solver.dt_s is the
    shortest step; steps lengthen up to dt_max_s while no disk would move more than
    displacement_fraction of the smallest radius in one step."""

    dt_max_s: Number = Field(
        gt=0, description="Longest step (s), ≥ solver.dt_s and ≤ the stability bound "
        "0.05·sqrt(r_min/g) (and the accelerogram's sampling interval)."
    )
    displacement_fraction: Number = Field(
        default=0.05, gt=0, le=0.5,
        description="κ of the displacement bound v_max·Δt ≤ κ·r_min (dimensionless); the "
        "θ-scheme's overlap per impact is then at most (1 − θ)·κ·r_min.",
    )


class SolverSpec(_Strict):
    """Moreau–Jean time stepping and the nonlinear Gauss–Seidel solver (SPEC §2)."""

    dt_s: Number = Field(
        default=5e-4,
        gt=0,
        description="Time step Δt (s); must satisfy dt ≤ 0.05·sqrt(r_min/g) for the smallest "
        "radius r_min.",
    )
    theta: Number = Field(
        default=0.5,
        ge=0.5,
        le=1.0,
        description="θ of the θ-method, in [0.5, 1] (dimensionless; 0.5 in the thesis).",
    )
    tolerance: Number | None = Field(
        default=None,
        gt=0,
        lt=1,
        description="Convergence threshold ε of the chosen measure: in m/s with convergence "
        "max_velocity_change (default 1e-4) or rms_velocity_change (1e-5); dimensionless "
        "with mean_impulse_change or sum_normal (1e-3; thesis 5e-4 biaxial, 5e-3 simple "
        "shear). A file that sets it must name its convergence measure.",
    )
    relative_tolerance: Number | None = Field(
        default=None,
        ge=0,
        lt=1,
        description="With convergence rms_velocity_change or max_velocity_change: stop below "
        "max(tolerance, relative_tolerance × the largest disk speed at the step's start) "
        "(dimensionless; default 1e-2 with max_velocity_change, 1e-3 with rms_velocity_change; "
        "0: the tolerance alone; not for the other measures).",
    )
    max_sweeps: Integer | None = Field(
        default=None, ge=1, description="Maximum Gauss–Seidel sweeps per step (count; "
        "default 1 000 with a velocity measure, 200 with the others)."
    )
    min_sweeps: Integer = Field(
        default=2,
        ge=1,
        description="Minimum Gauss–Seidel sweeps per step (count, at most max_sweeps). In a "
        "large packing at rest the warm-started impulses change little per sweep long before "
        "they balance the loads, so the convergence measure stops early and the packing "
        "creeps; a floor of sweeps removes that creep (docs/engine.md, \"Sweeps in "
        "quasi-static packings\").",
    )
    stall_sweeps: Integer = Field(
        default=0,
        ge=0,
        description="Stop a step's Gauss–Seidel sweeps at a window of this many sweeps that "
        "cut the convergence measure by less than 10 % (count; 0: sweep on to max_sweeps). "
        "The step counts as not converged. docs/benchmarks.md, \"Stalled steps\".",
    )
    convergence: Literal["mean_impulse_change", "sum_normal", "max_velocity_change",
                         "rms_velocity_change"] = Field(
        default="max_velocity_change",
        description="max_velocity_change (default): the largest change of a contact's "
        "relative velocity in a sweep, in m/s (docs/engine.md, \"A measure in velocity "
        "units\", \"The largest correction, and a slab of 6 000 disks\"); "
        "rms_velocity_change: the quadratic mean of the same changes over the active "
        "contacts; mean_impulse_change: mean relative change of the impulses between "
        "sweeps; sum_normal: relative change of ΣN (2.45, thesis).",
    )
    method: Literal["gauss_seidel", "coloured_gauss_seidel", "domain_gauss_seidel",
                    "mprgp"] = Field(
        default="gauss_seidel",
        description="Contact solver: gauss_seidel (serial nonlinear Gauss–Seidel in contact "
        "order, the reference); coloured_gauss_seidel (the same local solutions over "
        "graph-coloured contacts on all cores, bit-identical for any thread count); "
        "domain_gauss_seidel (the serial sweep ordered as two slabs of disks, swept on two "
        "cores, then their interface; bit-identical for any thread count); mprgp "
        "(projected conjugate gradient on all cores; needs convergence max_velocity_change). "
        "docs/engine.md, \"Solvers\"; speed and error in docs/benchmarks.md.",
    )
    acceleration: Literal["none", "anderson"] = Field(
        default="none",
        description="Anderson extrapolation of the Gauss–Seidel sweeps (either Gauss–Seidel "
        "method; same laws, measure and stopping rule): none or anderson "
        "(docs/engine.md, \"Solvers\").",
    )
    adaptive: AdaptiveStepSpec | None = Field(
        default=None,
        description="Adaptive time steps during the run (null: every step is dt_s); the "
        "preparation always steps dt_s.",
    )

    @model_validator(mode="after")
    def _stopping_rule(self) -> "SolverSpec":
        if "tolerance" in self.model_fields_set and "convergence" not in self.model_fields_set:
            raise ValueError(
                "tolerance is given without convergence: its unit is the measure's (m/s for "
                "the default max_velocity_change, a ratio for mean_impulse_change, the earlier "
                "default); fix: add convergence: mean_impulse_change to keep the "
                "old meaning, or convergence: max_velocity_change with a tolerance in m/s")
        if self.relative_tolerance not in (None, 0.0) and self.convergence not in VELOCITY_MEASURES:
            raise ValueError(
                f"relative_tolerance is a fraction of the disks' speed, but convergence "
                f"{self.convergence} is not measured in m/s; fix: set convergence: "
                "max_velocity_change, or remove relative_tolerance")
        for key, value in STOPPING_DEFAULTS[self.convergence].items():
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        return self


class DepositionSpec(_Strict):
    """Geometric deposition of the domains (SPEC §4)."""

    seed: Integer | None = Field(
        default=None, description="Random seed of the size draws (integer); null: run.seed."
    )


class RelaxationSpec(_Strict):
    """Relaxation under gravity to static equilibrium (SPEC §4)."""

    max_velocity_m_s: Number = Field(
        default=0.01, gt=0, description="Relaxed when every disk is slower than this (m/s)..."
    )
    kinetic_energy_ratio: Number = Field(
        default=1e-4,
        gt=0,
        description="... and the kinetic energy is below this fraction of its peak during the "
        "relaxation (dimensionless).",
    )
    max_time_s: Number = Field(
        default=60.0,
        gt=0,
        description="Give up after this simulated time (s); reported as not relaxed.",
    )
    allow_unrelaxed: Flag = Field(
        default=False,
        description="false: a preparation that misses the criterion within max_time_s stops "
        "`run` (exit code 3, the criterion named). true: the run goes on from the unrelaxed "
        "scene and summary.json's status says so.",
    )
    dt_s: Number | None = Field(
        default=None,
        gt=0,
        description="Time step of the relaxation (s); default: the solver's dt_s. The same "
        "stability bound applies (checked like solver.dt_s).",
    )
    method: Literal["settle_then_bond", "creep"] = Field(
        default="settle_then_bond",
        description="Preparation order (docs/preparation.md). settle_then_bond: settle without "
        "bonds, cemented lines (sigma_a > 0) with mu_s raised to 1.0, then cement everything "
        "and re-equilibrate. creep: a short settle with the cemented lines raised, the "
        "disk-disk bonds within domains, their mu_s lowered back while the slab creeps onto "
        "what holds it (its lines end at their friction limit), rest, then the disk-line bonds "
        "and a final equilibrium check.",
    )
    cement_lines_at_rest: list[str] | None = Field(
        default=None,
        description="Method creep: the lines (of those with sigma_a > 0) whose disk-line bonds "
        "form once the slab is at rest; null: all of them. A line left out starts the run at "
        "its residual, friction-only strength: the creep that brought the slab onto its "
        "buttress sheared it by far more than a bond's eps_t * l (docs/preparation.md).",
    )


class PreparationSpec(_Strict):
    """Building the relaxed scene (cached, see case_cache_key)."""

    deposition: DepositionSpec = Field(default_factory=DepositionSpec, description="Deposition.")
    relaxation: RelaxationSpec = Field(
        default_factory=RelaxationSpec, description="Relaxation criterion."
    )


class StopSpec(_Strict):
    """Stop once the mass is at rest again; checked only after every trigger has finished."""

    kinetic_energy_j: Number | None = Field(
        default=None, gt=0, description="Stop when the total kinetic energy is below this (J)."
    )
    max_velocity_m_s: Number | None = Field(
        default=None, gt=0, description="Stop when every disk is slower than this (m/s)."
    )


class RunSpec(_Strict):
    """The run after the relaxed state."""

    preparation: PreparationSpec = Field(
        default_factory=PreparationSpec, description="Deposition and relaxation."
    )
    duration_s: Number | None = Field(
        default=None,
        gt=0,
        description="Simulated time after the relaxed state (s); with `stop`, an upper bound.",
    )
    stop: StopSpec | None = Field(default=None, description="Stop criterion.")
    output_interval_s: Number = Field(
        default=1.0, gt=0, description="Simulated time between output frames (s)."
    )
    seed: Integer = Field(default=0, description="Random seed of the run (integer).")
    max_disks: Integer = Field(
        default=200_000,
        ge=1,
        description="Refuse a section expected to hold more disks than this (the estimate "
        "`slidesim check` prints); raise it for an intended large run.",
    )
