"""Case files: strict pydantic models, validation with fixes, resolved view, cache key.

A case file (YAML, INTERFACES.md "Case files") describes a scene and a run. Units are SI; angles
are in degrees where the key ends in ``_deg``; stresses and σ_a are per unit length of line (N/m)
on the 1 m slice (SPEC, "Units"). Paths inside a case are relative to the case file.

Validation happens in two passes:

1. pydantic checks types, ranges and unknown keys (every model has ``extra="forbid"``);
2. :func:`_cross_check` checks what needs the whole case: names used across sections, the
   geometry of the section (through :mod:`slidesim.scene.crosssection`), Δt against the smallest
   grain, the lines a trigger needs.

Every problem is reported at once by :class:`CaseError` as ``field.path: message (fix: ...)``.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from slidesim import __version__
from slidesim.loads.base import GRAVITY_M_S2
from slidesim.strict_types import Flag, Integer, Number
from slidesim.strength_targets import (StrengthTargetError, line_parameters,
                                       material_parameters)
from slidesim.yaml_input import YamlInputError, load_yaml

DT_SAFETY = 0.05
"""Δt criterion: dt ≤ DT_SAFETY·sqrt(r_min/g), i.e. g·dt² ≤ 0.0025·r_min over one step."""

CACHE_FORMAT = 1
"""Bumped when the content hashed by :func:`case_cache_key` changes meaning."""

LineRole = Literal["rupture_surface", "buttress", "separation_surface", "wall"]

Point = tuple[Number, Number]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


# --------------------------------------------------------------------------------------------
# section
# --------------------------------------------------------------------------------------------


class DomainSpec(_Strict):
    """One granular domain (a layer or formation) of an inline section."""

    name: str = Field(description="Domain name, unique in the section; used by `interactions`.")
    material: str = Field(description="Key of the domain's material in `materials`.")
    polygon: list[Point] = Field(
        min_length=3,
        description="Outline [[x, y], ...] in m (x along the slide direction, y up); "
        "closed implicitly (the last point joins the first).",
    )


class SectionLineSpec(_Strict):
    """One named line (a boundary of the box) of an inline section."""

    name: str = Field(description="Line name, unique in the section (e.g. SR, BF, SS).")
    role: LineRole = Field(
        description="rupture_surface (SR), buttress (BF), separation_surface (SS) or wall "
        "(a container wall with no strength role, e.g. the head scarp HS)."
    )
    points: list[Point] = Field(
        min_length=2, description="Polyline [[x, y], ...] in m; each pair of points is a segment."
    )


class SectionSpec(_Strict):
    """The cross-section: either `file`, or inline `domains` and `lines`."""

    file: str | None = Field(
        default=None,
        description="Section file relative to the case file: GeoJSON (.geojson, .json), WKT "
        "(.wkt), GeoPackage (.gpkg, extra `gis`) or DXF (.dxf, extra `cad`); coordinates in "
        "projected metres (x along the slide direction, y up). docs/sections.md: from QGIS.",
    )
    lines_file: str | None = Field(
        default=None,
        description="A second file holding the lines, when `file` holds only the domains.",
    )
    domains_layer: str | None = Field(
        default=None, description="GeoPackage: the layer of the domain polygons (default: "
        "every layer's polygons).",
    )
    lines_layer: str | None = Field(
        default=None, description="GeoPackage: the layer of the lines (default: every "
        "layer's lines).",
    )
    fields: dict[Literal["name", "material", "role", "kind"], str] | None = Field(
        default=None,
        description="Attribute names of the file's features when not name, material, role "
        "(e.g. {name: layer_id, material: unit}).",
    )
    domains: list[DomainSpec] | None = Field(
        default=None, description="Inline domains (instead of `file`)."
    )
    lines: list[SectionLineSpec] | None = Field(
        default=None, description="Inline named lines (instead of `file`)."
    )


# --------------------------------------------------------------------------------------------
# materials, interactions, lines
# --------------------------------------------------------------------------------------------


class GrainsSpec(_Strict):
    """Grain (disk) size distribution of a material (SPEC §1)."""

    d_min_m: Number = Field(gt=0, description="Smallest disk diameter (m).")
    d_max_m: Number = Field(gt=0, description="Largest disk diameter (m).")
    law: Literal["uniform_volume", "uniform_number", "sieve"] = Field(
        default="uniform_volume",
        description="uniform_volume: cumulative area fraction linear in d (P(d) ∝ d⁻² by "
        "number, thesis); uniform_number: d uniform by number; sieve: the `sieve` table.",
    )
    sieve: list[tuple[Number, Number]] | None = Field(
        default=None,
        description="Sieve curve [[d (m), cumulative area fraction passing (0..1)], ...], d "
        "increasing from d_min_m (fraction 0) to d_max_m (fraction 1); only with law: sieve.",
    )


class BondSpec(_Strict):
    """Cemented bond creation and breaking (SPEC §3, fig. 2.17)."""

    delta_cre: Number = Field(
        default=0.02,
        gt=0,
        description="A bond is created where the gap is below delta_cre·ℓ, ℓ the mean "
        "diameter of the pair (dimensionless).",
    )
    eps_n: Number = Field(
        default=0.02,
        gt=0,
        description="Normal semi-axis of the breaking ellipse, as a fraction of ℓ (dimensionless).",
    )
    eps_t: Number = Field(
        default=0.02,
        gt=0,
        description="Tangential semi-axis of the breaking ellipse, as a fraction of ℓ "
        "(dimensionless).",
    )


class StrengthSpec(_Strict):
    """A material's strength target, mapped to μ_s, μ_r, σ_a by a calibration table (docs/calibration.md).
    """

    phi_peak_deg: Number = Field(gt=0, lt=90, description="Peak friction angle φ*_P of the "
                                 "material's biaxial test (degrees).")
    c_peak_kpa: Number = Field(ge=0, description="Peak cohesion c (kPa: kN per metre of "
                               "section per metre of depth, the 2D tables' kN/m).")
    phi_res_deg: Number | None = Field(default=None, gt=0, lt=90, description="Residual "
                                       "friction angle φ*_R (degrees); null: not a target.")


class LineStrengthSpec(_Strict):
    """A line's strength target: μ_s = tan φ, σ_a = c / tan φ (eqs. 5.1–5.4, φ* ≈ φ_s, c ≈ σ_a tan φ*).
    """

    phi_deg: Number = Field(ge=0, lt=90, description="Friction angle φ* of the line (degrees).")
    c_kpa: Number = Field(default=0.0, ge=0, description="Cohesion c of the line (kPa).")


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1e-300)


def _check_against_target(owner: str, given: dict, mapped: dict) -> None:
    """Contact parameters given beside a strength target must be the target's (a resolved
    case printed by ``slidesim check`` holds both); otherwise one of the two must go."""
    differ = [k for k, v in given.items() if not _same(float(v), float(mapped[k]))]
    if differ:
        raise ValueError(f"{owner} gives both strength and {', '.join(differ)} (which the "
                         f"strength target maps to {', '.join(f'{k} = {mapped[k]:.6g}' for k in differ)}); "
                         "fix: give either strength or the contact parameters, not both")


class MaterialSpec(_Strict):
    """A granular material: density, grain sizes, contact parameters or a strength target (SPEC §1, §3).
    """

    density_kg_m3: Number = Field(default=2600.0, gt=0, description="Grain density ρ (kg/m³).")
    grains: GrainsSpec = Field(description="Grain size distribution.")
    strength: StrengthSpec | None = Field(
        default=None, description="Strength target {phi_peak_deg, c_peak_kpa[, phi_res_deg]} "
        "instead of mu_s, mu_r, sigma_a_n_m: the bundled calibration table's parameters that "
        "give it (printed by slidesim check; a target the table does not reach is refused)."
    )
    mu_s: Number | None = Field(default=None, ge=0, description="Sliding friction coefficient "
                                "μ_s (dimensionless, ≥ 0); required unless strength is given.")
    mu_r: Number = Field(
        default=0.0, ge=0, description="Rolling friction coefficient μ_r (dimensionless, ≥ 0)."
    )
    sigma_a_n_m: Number = Field(
        default=0.0,
        ge=0,
        description="Bond strength σ_a per unit length (N/m); f_a = σ_a·ℓ; 0 for a "
        "cohesionless material.",
    )
    bond: BondSpec = Field(default_factory=BondSpec, description="Bond creation and breaking.")
    _mapping: Any = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _contact_parameters(self) -> "MaterialSpec":
        if self.strength is None:
            if self.mu_s is None:
                raise ValueError("mu_s is required; fix: add mu_s (and mu_r, sigma_a_n_m), or "
                                 "a strength target strength: {phi_peak_deg, c_peak_kpa}")
            return self
        target = self.strength
        try:
            mapping = material_parameters(target.phi_peak_deg, target.c_peak_kpa,
                                          target.phi_res_deg)
        except StrengthTargetError as exc:
            raise ValueError(f"strength: {exc}") from None
        mapped = {"mu_s": mapping.mu_s, "mu_r": mapping.mu_r, "sigma_a_n_m": mapping.sigma_a_n_m}
        given = {k: getattr(self, k) for k in mapped if k in self.model_fields_set}
        _check_against_target("the material", given, mapped)
        self.mu_s, self.mu_r, self.sigma_a_n_m = mapping.mu_s, mapping.mu_r, mapping.sigma_a_n_m
        self._mapping = mapping
        return self

    @property
    def strength_mapping(self):
        """The :class:`~slidesim.strength_targets.MaterialMapping` of a strength target, or
        None when the contact parameters were given."""
        return self._mapping


class InteractionSpec(_Strict):
    """Override of the contact parameters for one pair of domains and/or lines."""

    between: list[str] = Field(
        min_length=2,
        max_length=2,
        description="The pair [a, b]: names of domains or lines (a line with a domain, two "
        "domains, or a domain with itself).",
    )
    mu_s: Number | None = Field(
        default=None, ge=0, description="Sliding friction μ_s (dimensionless); null: default."
    )
    mu_r: Number | None = Field(
        default=None, ge=0, description="Rolling friction μ_r (dimensionless); null: default."
    )
    sigma_a_n_m: Number | None = Field(
        default=None, ge=0, description="Bond strength σ_a (N/m); null: default."
    )


class ResidualSpec(_Strict):
    """A line's strength once a disk's bond with it has broken (cohesion breaking)."""

    mu_s: Number | None = Field(
        default=None,
        ge=0,
        description="Residual sliding friction (dimensionless); null: the line's mu_s.",
    )
    mu_r: Number | None = Field(
        default=None,
        ge=0,
        description="Residual rolling friction (dimensionless); null: the line's mu_r.",
    )
    sigma_a_n_m: Number = Field(
        default=0.0, ge=0, description="Residual bond strength (N/m); 0: purely frictional."
    )


class SlipWeakeningSpec(_Strict):
    """Slip weakening of a line (SPEC §3, thesis 5.3.3, fig. 5.8)."""

    mu_0: Number | None = Field(
        default=None,
        ge=0,
        description="Friction while the disk's displacement since the trigger began is below "
        "d_c_m (dimensionless); null: the line's mu_s.",
    )
    mu_c: Number = Field(
        default=0.0, ge=0, description="Friction once the displacement exceeds d_c_m (dimensionless)."
    )
    d_c_m: Number = Field(default=5.0, gt=0, description="Critical slip distance D_c (m).")


class LineSpec(_Strict):
    """Strength of a named line of the section (SPEC §3 "Line interfaces", table 5.2)."""

    role: LineRole | None = Field(
        default=None, description="Role; null: the role given in the section (must agree)."
    )
    mu_s: Number = Field(
        default=0.0,
        ge=0,
        description="Sliding friction μ_s = tan φ* of the line (dimensionless), intact (peak).",
    )
    mu_r: Number = Field(
        default=0.0, ge=0, description="Rolling friction μ_r of the line (dimensionless)."
    )
    sigma_a_n_m: Number = Field(
        default=0.0,
        ge=0,
        description="Bond strength σ_a of the disk–line contacts (N/m), intact (peak); "
        "A* ≈ σ_a and c ≈ σ_a·tan φ* (5.1–5.4).",
    )
    residual: ResidualSpec | None = Field(
        default=None,
        description="Strength after a disk's bond with the line breaks; null: same friction, "
        "σ_a = 0.",
    )
    slip_weakening: SlipWeakeningSpec | None = Field(
        default=None, description="Displacement-dependent friction; null: none."
    )
    bond: BondSpec = Field(
        default_factory=BondSpec, description="Creation and breaking of disk–line bonds."
    )
    strength: LineStrengthSpec | None = Field(
        default=None, description="Strength target {phi_deg, c_kpa} instead of mu_s and "
        "sigma_a_n_m: μ_s = tan φ, σ_a = c / tan φ (eqs. 5.1–5.4)."
    )

    @model_validator(mode="after")
    def _contact_parameters(self) -> "LineSpec":
        if self.strength is None:
            return self
        try:
            mu_s, sigma_a = line_parameters(self.strength.phi_deg, self.strength.c_kpa)
        except StrengthTargetError as exc:
            raise ValueError(f"strength: {exc}") from None
        mapped = {"mu_s": mu_s, "sigma_a_n_m": sigma_a}
        given = {k: getattr(self, k) for k in mapped if k in self.model_fields_set}
        _check_against_target("the line", given, mapped)
        self.mu_s, self.sigma_a_n_m = mu_s, sigma_a
        return self


# --------------------------------------------------------------------------------------------
# triggers
# --------------------------------------------------------------------------------------------


class WaterTableSpec(_Strict):
    """A rising water table (SPEC §6, thesis 5.2.3, 5.3.4)."""

    line: str | None = Field(
        default=None,
        description="Reference line the table is measured from; null: the line with role "
        "rupture_surface.",
    )
    dip_deg: Number | None = Field(
        default=None,
        ge=-90,
        le=90,
        description="Dip of a straight table (degrees, positive when it descends towards +x); "
        "at height 0 it passes through the lower end of the reference line and the height is "
        "measured normal to it; null (and no polyline): parallel to the reference line "
        "(bedding), F_p = V·γ_w·cos θ normal to it.",
    )
    polyline: list[Point] | None = Field(
        default=None,
        description="Trace of the table at height 0, [[x, y], ...] in m; the height raises it "
        "vertically. Instead of dip_deg.",
    )
    rise_rate_m_s: Number | None = Field(
        default=None, gt=0, description="Constant rise rate of the table (m/s), from height 0."
    )
    schedule: list[tuple[Number, Number]] | None = Field(
        default=None,
        description="Height history [[t (s), h (m)], ...], t from the trigger start, "
        "increasing; linear in between. Instead of rise_rate_m_s.",
    )
    final_height_m: Number | None = Field(
        default=None,
        ge=0,
        description="Height where the rise stops (m); required with rise_rate_m_s; null with "
        "a schedule: its last height.",
    )
    start_s: Number = Field(
        default=0.0, ge=0, description="Delay after the relaxed state before the rise starts (s)."
    )
    d_c_m: Number = Field(
        default=5.0,
        gt=0,
        description="Displacement after which a disk's buoyancy is switched off (m): "
        "dynamic, dilatant flow is treated as dry.",
    )
    gamma_w_n_m3: Number = Field(
        default=9810.0, gt=0, description="Unit weight of water γ_w (N/m³)."
    )


class SeismicSpec(_Strict):
    """A base acceleration applied to the box."""

    accelerogram: str = Field(
        description="CSV file (relative to the case file) with columns t (s), a_x (m/s²), "
        "a_y (m/s²)."
    )
    scale: Number = Field(default=1.0, description="Factor applied to the accelerations (dimensionless).")
    start_s: Number = Field(
        default=0.0, ge=0, description="Delay after the relaxed state before t = 0 of the record (s)."
    )


class ErosionSpec(_Strict):
    """Erosion: disks inside a window moving along a line are removed."""

    line: str = Field(description="Name of the line the window moves along.")
    window_m: Number = Field(gt=0, description="Length of the window along the line (m).")
    speed_m_s: Number = Field(gt=0, description="Speed of the window along the line (m/s).")
    start_m: Number = Field(
        default=0.0, ge=0, description="Start of the window, arc length from the line's first point (m)."
    )


class TriggersSpec(_Strict):
    """Triggers applied after the relaxed state; any combination, or none."""

    water_table: WaterTableSpec | None = Field(default=None, description="Rising water table.")
    seismic: SeismicSpec | None = Field(default=None, description="Seismic accelerogram.")
    erosion: ErosionSpec | None = Field(default=None, description="Erosion window.")


# --------------------------------------------------------------------------------------------
# solver and run
# --------------------------------------------------------------------------------------------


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
    tolerance: Number = Field(
        default=1e-3,
        gt=0,
        lt=1,
        description="Convergence threshold ε of the chosen measure (dimensionless; thesis "
        "5e-4 biaxial, 5e-3 simple shear; in m/s with convergence max_velocity_change or "
        "rms_velocity_change).",
    )
    relative_tolerance: Number = Field(
        default=0.0,
        ge=0,
        lt=1,
        description="With convergence max_velocity_change or rms_velocity_change: stop below "
        "max(tolerance, relative_tolerance × the largest disk speed at the step's start) "
        "(dimensionless; 0: the tolerance alone).",
    )
    max_sweeps: Integer = Field(
        default=200, ge=1, description="Maximum Gauss–Seidel sweeps per step (count)."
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
    convergence: Literal["mean_impulse_change", "sum_normal", "max_velocity_change",
                         "rms_velocity_change"] = Field(
        default="mean_impulse_change",
        description="mean_impulse_change: mean relative change of the impulses between "
        "sweeps; sum_normal: relative change of ΣN (2.45, thesis); max_velocity_change: the "
        "largest change of a contact's relative velocity in a sweep, with tolerance in m/s "
        "(docs/engine.md, \"A measure in velocity units\"); rms_velocity_change: their "
        "quadratic mean over the active contacts, in m/s.",
    )
    method: Literal["gauss_seidel", "coloured_gauss_seidel", "mprgp"] = Field(
        default="gauss_seidel",
        description="Contact solver: gauss_seidel (serial nonlinear Gauss–Seidel in contact "
        "order, the reference); coloured_gauss_seidel (the same local solutions over "
        "graph-coloured contacts on all cores, bit-identical for any thread count); mprgp "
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


class Case(_Strict):
    """A whole case file."""

    description: str = Field(default="", description="Free text: what the case is.")
    section: SectionSpec = Field(description="The cross-section.")
    materials: dict[str, MaterialSpec] = Field(
        min_length=1, description="Materials by name, used by the section's domains."
    )
    interactions: list[InteractionSpec] = Field(
        default_factory=list,
        description="Pair overrides; defaults: a domain with itself uses its material, two "
        "domains the smaller μ_s and μ_r of their materials and σ_a = 0, a line with a domain "
        "the line's values.",
    )
    lines: dict[str, LineSpec] = Field(
        default_factory=dict,
        description="Strength of the section's lines by name; an unlisted line is "
        "frictionless and cohesionless.",
    )
    triggers: TriggersSpec = Field(default_factory=TriggersSpec, description="Triggers.")
    solver: SolverSpec = Field(default_factory=SolverSpec, description="Solver settings.")
    run: RunSpec = Field(default_factory=RunSpec, description="Run settings.")

    _source_text: str = PrivateAttr(default="")
    _source_path: Path | None = PrivateAttr(default=None)
    _base_dir: Path = PrivateAttr(default_factory=Path.cwd)
    _cross_section: Any = PrivateAttr(default=None)
    _domain_materials: dict[str, str] = PrivateAttr(default_factory=dict)
    _line_roles: dict[str, str] = PrivateAttr(default_factory=dict)
    _size: Any = PrivateAttr(default=None)
    _section_notes: list[str] = PrivateAttr(default_factory=list)

    @property
    def section_notes(self) -> list[str]:
        """What reading the section file changed (Z dropped, parts joined, units converted)."""
        return list(self._section_notes)

    @property
    def size_estimate(self) -> Any:
        """The :class:`~slidesim.scene.size_estimate.SizeEstimate` made when validated."""
        return self._size

    @property
    def source_text(self) -> str:
        """The case file's text as read (stored in result files)."""
        return self._source_text

    @property
    def source_path(self) -> Path | None:
        """Absolute path of the case file, if loaded from a file."""
        return self._source_path

    @property
    def base_dir(self) -> Path:
        """Directory that relative paths in the case refer to."""
        return self._base_dir

    @property
    def cross_section(self) -> Any:
        """The :class:`slidesim.scene.crosssection.CrossSection` loaded during validation."""
        return self._cross_section

    @property
    def domain_materials(self) -> dict[str, str]:
        """Domain name → material name, in section order."""
        return dict(self._domain_materials)

    @property
    def line_roles(self) -> dict[str, str]:
        """Line name → role, in section order."""
        return dict(self._line_roles)

    def path_of(self, relative: str) -> Path:
        """Absolute path of a path written in the case (relative to the case file)."""
        p = Path(relative).expanduser()
        return p if p.is_absolute() else (self._base_dir / p).resolve()

    def resolved_lines(self) -> dict[str, dict[str, Any]]:
        """Every section line with all its strength parameters filled in."""
        out: dict[str, dict[str, Any]] = {}
        for name, role in self._line_roles.items():
            spec = self.lines.get(name, LineSpec())
            d = spec.model_dump(mode="json")
            d["role"] = role
            res = spec.residual or ResidualSpec()
            d["residual"] = {
                "mu_s": spec.mu_s if res.mu_s is None else res.mu_s,
                "mu_r": spec.mu_r if res.mu_r is None else res.mu_r,
                "sigma_a_n_m": res.sigma_a_n_m,
            }
            if spec.slip_weakening is not None:
                sw = spec.slip_weakening
                d["slip_weakening"]["mu_0"] = spec.mu_s if sw.mu_0 is None else sw.mu_0
            out[name] = d
        return out

    def interaction_table(self) -> dict[tuple[str, str], dict[str, float]]:
        """Contact parameters for every pair (domain × domain, line × domain), overrides applied.

        Keys are name pairs in section order (a domain with itself included); values have
        ``mu_s``, ``mu_r``, ``sigma_a_n_m``.
        """
        from slidesim.interactions import Interaction, mix_domains

        domains = list(self._domain_materials)
        lines = self.resolved_lines()
        table: dict[tuple[str, str], dict[str, float]] = {}
        for i, a in enumerate(domains):
            ma = self.materials[self._domain_materials[a]]
            for b in domains[i:]:
                mb = self.materials[self._domain_materials[b]]
                if a == b:
                    table[(a, b)] = {"mu_s": ma.mu_s, "mu_r": ma.mu_r, "sigma_a_n_m": ma.sigma_a_n_m}
                else:  # the API's mixing rule (slidesim.interactions.mix_domains)
                    mixed = mix_domains(Interaction(mu_s=ma.mu_s, mu_r=ma.mu_r),
                                        Interaction(mu_s=mb.mu_s, mu_r=mb.mu_r))
                    table[(a, b)] = {"mu_s": mixed.mu_s, "mu_r": mixed.mu_r,
                                     "sigma_a_n_m": mixed.sigma_a}
        for line, spec in lines.items():
            for b in domains:
                table[(line, b)] = {k: spec[k] for k in ("mu_s", "mu_r", "sigma_a_n_m")}
        for inter in self.interactions:
            key = _pair_key(table, *inter.between)
            if key is None:
                continue
            for k in ("mu_s", "mu_r", "sigma_a_n_m"):
                value = getattr(inter, k)
                if value is not None:
                    table[key][k] = value
        return table

    def resolved(self) -> dict[str, Any]:
        """The case with every default filled in and every path absolute (JSON-compatible)."""
        d = self.model_dump(mode="json")
        d["section"] = {k: v for k, v in d["section"].items() if v is not None}
        if self.section.file is not None:
            d["section"]["file"] = str(self.path_of(self.section.file))
            if self.section.lines_file is not None:
                d["section"]["lines_file"] = str(self.path_of(self.section.lines_file))
        d["lines"] = self.resolved_lines()
        wt = self.triggers.water_table
        if wt is not None:
            w = d["triggers"]["water_table"]
            if wt.line is None:
                w["line"] = next(
                    (n for n, r in self._line_roles.items() if r == "rupture_surface"), None
                )
            if wt.final_height_m is None and wt.schedule:
                w["final_height_m"] = wt.schedule[-1][1]
        if self.triggers.seismic is not None:
            d["triggers"]["seismic"]["accelerogram"] = str(
                self.path_of(self.triggers.seismic.accelerogram)
            )
        dep = d["run"]["preparation"]["deposition"]
        if dep["seed"] is None:
            dep["seed"] = self.run.seed
        return d


SCHEMA_MODELS: tuple[type[BaseModel], ...] = (
    Case,
    SectionSpec,
    DomainSpec,
    SectionLineSpec,
    MaterialSpec,
    StrengthSpec,
    GrainsSpec,
    BondSpec,
    InteractionSpec,
    LineSpec,
    LineStrengthSpec,
    ResidualSpec,
    SlipWeakeningSpec,
    TriggersSpec,
    WaterTableSpec,
    SeismicSpec,
    ErosionSpec,
    SolverSpec,
    AdaptiveStepSpec,
    RunSpec,
    PreparationSpec,
    DepositionSpec,
    RelaxationSpec,
    StopSpec,
)
"""The models of a case file, in the order the schema reference documents them."""


def _pair_key(table: dict, a: str, b: str) -> tuple[str, str] | None:
    if (a, b) in table:
        return (a, b)
    if (b, a) in table:
        return (b, a)
    return None


# --------------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    """One validation problem: where, what, and how to fix it."""

    path: str
    message: str
    fix: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message} (fix: {self.fix})"


class CaseError(ValueError):
    """A case file is invalid; ``str()`` lists every problem, one per line."""

    def __init__(self, problems: list[Problem], source: str | Path | None = None):
        self.problems = list(problems)
        self.source = str(source) if source is not None else None
        head = f"{len(self.problems)} problem(s) in case"
        if self.source:
            head += f" {self.source}"
        super().__init__(head + ":\n" + "\n".join(f"  - {p}" for p in self.problems))

    def as_dicts(self) -> list[dict[str, str]]:
        return [{"path": p.path, "message": p.message, "fix": p.fix} for p in self.problems]


_FIX_HINTS = {
    "mu_s": "a friction coefficient is tan of the friction angle, ≥ 0 (e.g. 0.3 for 16.7°)",
    "mu_r": "a rolling friction coefficient is ≥ 0 (e.g. 0.1)",
    "mu_0": "a friction coefficient is ≥ 0",
    "mu_c": "a friction coefficient is ≥ 0",
    "sigma_a_n_m": "σ_a is a bond strength in N/m, ≥ 0 (0 for no cohesion)",
    "theta": "use θ between 0.5 (the thesis' value) and 1 (implicit Euler)",
    "dt_s": "give the time step in seconds, e.g. 5e-4",
    "d_min_m": "give the diameter in metres, > 0",
    "d_max_m": "give the diameter in metres, > 0",
}


_UNIT_SUFFIXES = (("_kg_m3", "kg/m³"), ("_n_m3", "N/m³"), ("_n_m", "N/m"), ("_m_s2", "m/s²"),
                  ("_m_s", "m/s"), ("_deg", "degrees"), ("_s", "seconds"), ("_m", "metres"),
                  ("_j", "J"))
"""Key suffix → unit, longest first (a key ends in its unit: dt_s, d_c_m, sigma_a_n_m)."""

_DIMENSIONLESS = frozenset({"mu_s", "mu_r", "mu_0", "mu_c", "eps_n", "eps_t", "delta_cre", "theta",
                            "kinetic_energy_ratio", "tolerance", "scale"})


def _unit_of(key: str) -> str:
    """The unit a key's suffix names ("" for a dimensionless or unitless key such as mu_s)."""
    if key in _DIMENSIONLESS:
        return ""
    return next((unit for suffix, unit in _UNIT_SUFFIXES if key.endswith(suffix)), "")


def _fmt_path(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _unwrap(annotation: Any) -> list[Any]:
    """The member types of an annotation (Optional/Union/list/dict peeled)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        out = []
        for arg in typing.get_args(annotation):
            out.extend(_unwrap(arg))
        return out
    return [annotation]


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that holds the last key of ``loc`` (for unknown-key suggestions)."""
    current: Any = Case
    for part in loc[:-1]:
        candidates = _unwrap(current)
        nxt = None
        for c in candidates:
            origin = typing.get_origin(c)
            if isinstance(c, type) and issubclass(c, BaseModel) and isinstance(part, str):
                if part in c.model_fields:
                    nxt = c.model_fields[part].annotation
            elif origin is dict:
                nxt = typing.get_args(c)[1]
            elif origin is list and isinstance(part, int):
                nxt = typing.get_args(c)[0]
            if nxt is not None:
                break
        if nxt is None:
            return None
        current = nxt
    for c in _unwrap(current):
        if isinstance(c, type) and issubclass(c, BaseModel):
            return c
    return None


def _closest(name: str, options: list[str]) -> str:
    match = difflib.get_close_matches(name, options, n=1, cutoff=0.5)
    return f"; did you mean '{match[0]}'?" if match else ""


def _problem_from_pydantic(err: dict[str, Any]) -> Problem:
    loc = tuple(err["loc"])
    path = _fmt_path(loc)
    kind = err["type"]
    key = next((p for p in reversed(loc) if isinstance(p, str)), "")
    got = err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        model = _model_at(loc)
        known = sorted(model.model_fields) if model else []
        fix = "remove it or correct the spelling"
        if known:
            fix += f"; known keys here: {', '.join(known)}{_closest(str(loc[-1]), known)}"
        return Problem(path, f"unknown key '{loc[-1]}'", fix)
    if kind == "missing" and isinstance(loc[-1], int):
        return Problem(_fmt_path(loc[:-1]), "incomplete pair: expected two numbers",
                       "write each row as [a, b], e.g. [x, y] in m or [t (s), h (m)]")
    if kind == "missing":
        return Problem(path, "required key is missing", f"add '{loc[-1]}' (see docs/case-schema.md)")
    if kind in ("greater_than_equal", "greater_than", "less_than_equal", "less_than"):
        bound = {"greater_than_equal": "≥", "greater_than": ">", "less_than_equal": "≤",
                 "less_than": "<"}[kind]
        limit = next(iter(ctx.values()), "?")
        if key == "theta":
            return Problem(path, f"θ must be in [0.5, 1], got {got}", _FIX_HINTS["theta"])
        hint = _FIX_HINTS.get(key, f"use a value {bound} {limit}")
        return Problem(path, f"must be {bound} {limit}, got {got}", hint)
    if kind == "finite_number":
        return Problem(path, f"must be a finite number, got {got}",
                       "give a number (.inf and .nan are not allowed; to leave a value out, "
                       "delete the key)")
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        integer = kind.startswith("int")
        unit = _unit_of(key)
        what = "an integer" if integer else "a number"
        fix = ("write a whole number without a decimal point" if integer else
               "write a plain number") + (f" in {unit} (SI; no unit text)" if unit else "")
        if isinstance(got, bool):
            fix += "; true/false are not numbers"
        return Problem(path, f"expected {what}, got {got!r}", fix)
    if kind in ("bool_type", "bool_parsing"):
        return Problem(path, f"expected true or false, got {got!r}", "write true or false")
    shapes = {"tuple_type": ("a pair [a, b]", "write [x, y] in m, or [t (s), h (m)]"),
              "list_type": ("a list [...]", "write a YAML list, e.g. [[0, 0], [10, 0], [10, 5]]"),
              "dict_type": ("a mapping {key: value}", "write the keys of this section as "
                            "key: value (see docs/case-schema.md)"),
              "model_type": ("a mapping {key: value}", "write the keys of this section as "
                             "key: value (see docs/case-schema.md)"),
              "string_type": ("a text value", "write a name or text (quote it if it looks "
                              "like a number)")}
    if kind in shapes:
        what, fix = shapes[kind]
        return Problem(path, f"expected {what}, got {got!r}"[:200], fix)
    if kind in ("too_long", "too_short"):
        if loc and isinstance(got, (list, tuple)) and kind == "too_long" and len(got) > 2 and \
                all(not isinstance(v, (list, dict)) for v in got):
            return Problem(path, f"expected a pair [a, b], got {len(got)} values",
                           "write each row as [a, b]")
        limit = ctx.get("min_length" if kind == "too_short" else "max_length", "?")
        return Problem(path, f"has {ctx.get('actual_length', '?')} item(s); "
                       f"{'at least' if kind == 'too_short' else 'at most'} {limit} needed",
                       "see docs/case-schema.md for this key")
    if kind == "literal_error":
        return Problem(path, f"invalid value {got!r}", f"use one of {ctx.get('expected', '?')}")
    return Problem(path, err["msg"], "see docs/case-schema.md for this key")


# --------------------------------------------------------------------------------------------
# loading and cross-field validation
# --------------------------------------------------------------------------------------------


def load_case(path: str | Path) -> Case:
    """Read, parse (:func:`slidesim.yaml_input.load_yaml`: safe, duplicate keys refused) and
    validate a case file; raise :class:`CaseError`."""
    path = Path(path).expanduser()
    if path.is_dir():
        raise CaseError([Problem("CASE", f"{path} is a folder", "give the case file (.yaml) "
                                 "inside it")], path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CaseError(
            [Problem("CASE", f"cannot read {path}: {exc.strerror or exc}", "give an existing case file")],
            path,
        ) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CaseError([Problem("(file)", f"not UTF-8 text (byte {exc.start} is "
                                 f"0x{raw[exc.start]:02x})",
                                 "save the case file as UTF-8 (a text editor's encoding menu)")],
                        path) from None
    try:
        data = load_yaml(text)
    except YamlInputError as exc:
        where = f" at line {exc.line}, column {exc.column}" if exc.line is not None else ""
        raise CaseError(
            [Problem("(file)", f"YAML syntax error{where}: {exc.reason}",
                     "correct the YAML (indentation, colons, brackets; each key once)")],
            path,
        ) from None
    return parse_case(data, base_dir=path.resolve().parent, source_text=text, source_path=path)


def parse_case(
    data: Any,
    base_dir: str | Path = ".",
    source_text: str = "",
    source_path: str | Path | None = None,
) -> Case:
    """Validate already-parsed case data (a dict); raise :class:`CaseError`."""
    if not isinstance(data, dict):
        raise CaseError(
            [Problem("(top level)", f"expected a mapping of sections, got {type(data).__name__}",
                     "start the file with keys such as section:, materials:, run:")],
            source_path,
        )
    try:
        case = Case.model_validate(data)
    except ValidationError as exc:
        problems = [_problem_from_pydantic(e) for e in exc.errors()]
        raise CaseError(problems, source_path) from None
    case._source_text = source_text
    case._source_path = Path(source_path).resolve() if source_path is not None else None
    case._base_dir = Path(base_dir).resolve()
    problems = _cross_check(case)
    if problems:
        raise CaseError(problems, source_path)
    return case


def _names_and_attr(collection: Any, attr: str) -> dict[str, Any]:
    """name → attribute for a CrossSection's domains or lines (list or mapping)."""
    out: dict[str, Any] = {}
    if collection is None:
        return out
    items = collection.items() if isinstance(collection, dict) else [(None, v) for v in collection]
    for key, item in items:
        name = key
        if name is None:
            name = item.get("name") if isinstance(item, dict) else getattr(item, "name", None)
        value = item.get(attr) if isinstance(item, dict) else getattr(item, attr, None)
        if name is not None:
            out[str(name)] = value
    return out


def _check_section(case: Case, problems: list[Problem]) -> None:
    """Form of `section`, names, and its geometry through slidesim.scene.crosssection."""
    sec = case.section
    inline = sec.domains is not None or sec.lines is not None
    if sec.file is not None and inline:
        problems.append(Problem("section", "both `file` and inline `domains`/`lines` are given",
                                "keep either file: or domains: with lines:"))
        return
    if sec.file is None and not inline:
        problems.append(Problem("section", "no geometry: neither `file` nor `domains`/`lines`",
                                "add file: PATH.geojson, or inline domains: and lines:"))
        return
    if sec.file is None and (sec.lines_file or sec.domains_layer or sec.lines_layer or sec.fields):
        problems.append(Problem("section", "lines_file, domains_layer, lines_layer and fields "
                                "go with `file`", "add file: or remove them"))
        return
    if sec.file is not None:
        for key in ("file", "lines_file"):
            if getattr(sec, key) is None:
                continue
            path = case.path_of(getattr(sec, key))
            if path.is_dir():
                problems.append(Problem(f"section.{key}", f"{path} is a folder, not a section "
                                        "file", "give the .geojson, .gpkg, .dxf or .wkt file "
                                        "inside it"))
                return
            if not path.is_file():
                problems.append(Problem(f"section.{key}", f"file not found: {path}",
                                        "give a path relative to the case file"))
                return
    else:
        if not sec.domains:
            problems.append(Problem("section.domains", "no domains", "add at least one domain"))
        if not sec.lines:
            problems.append(Problem("section.lines", "no lines", "add the lines of the box"))
        if not sec.domains or not sec.lines:
            return
        seen: set[str] = set()
        for i, dom in enumerate(sec.domains):
            if dom.name in seen:
                problems.append(Problem(f"section.domains[{i}].name", f"duplicate name '{dom.name}'",
                                        "give every domain a unique name"))
            seen.add(dom.name)
        for i, line in enumerate(sec.lines):
            if line.name in seen:
                problems.append(Problem(f"section.lines[{i}].name", f"duplicate name '{line.name}'",
                                        "give every domain and line a unique name"))
            seen.add(line.name)
        known = list(case.materials)
        for i, dom in enumerate(sec.domains):
            if dom.material not in case.materials:
                problems.append(Problem(
                    f"section.domains[{i}].material",
                    f"unknown material '{dom.material}' for domain '{dom.name}'; known materials: "
                    f"{', '.join(known)}",
                    f"add materials.{dom.material} or use one of the known materials"
                    f"{_closest(dom.material, known)}",
                ))
        case._domain_materials = {d.name: d.material for d in sec.domains}
        case._line_roles = {line.name: line.role for line in sec.lines}
        _check_extent_inline(case, problems)

    try:
        from slidesim.scene import crosssection
    except ImportError as exc:  # the geometry module is part of the package
        problems.append(Problem("section", f"cannot check the geometry: {exc}",
                                "install slidesim completely (slidesim.scene.crosssection)"))
        return
    spec = sec.model_dump(mode="json", exclude_none=True)
    try:
        from slidesim.scene import section_files

        roles = {name: spec_.role for name, spec_ in case.lines.items() if spec_.role}
        cs = section_files.load_section(spec, case.base_dir, line_roles=roles)
        # Inline materials were checked above with exact paths; let validate() see them as known
        # so the same mistake is not reported twice.
        materials = set(case.materials)
        if sec.domains:
            materials |= {d.material for d in sec.domains}
        crosssection.validate(cs, materials=materials)
    except crosssection.SectionError as exc:
        items = [s.strip().removeprefix("- ").strip() for s in str(exc).splitlines()]
        items = [s for s in items if s and not (s.endswith(":") and len(items) > 1)]
        mentions_degrees = False
        reported = any(p.path.startswith("section") and "duplicate name" in p.message
                       for p in problems)
        if reported:
            items = [s for s in items if not s.startswith("duplicate name")]  # reported above
        for item in items or ([] if reported else [str(exc)]):
            message, sep, fix = item.partition("; ")
            if not sep:
                message, fix = item, _section_fix(item)
            mentions_degrees |= "degree" in message
            problems.append(Problem(_section_item_path(sec, message), message, fix))
        if mentions_degrees:  # the section-level check says it better than the per-domain one
            problems[:] = [p for p in problems
                           if not (p.path.startswith("section.domains") and "degrees" in p.message)]
        return
    case._cross_section = cs
    case._section_notes = list(getattr(cs, "notes", []))
    if sec.file is not None:
        case._domain_materials = {
            k: (v if v is not None else k)
            for k, v in _names_and_attr(getattr(cs, "domains", None), "material").items()
        }
        case._line_roles = {
            k: (v if v is not None else "wall")
            for k, v in _names_and_attr(getattr(cs, "lines", None), "role").items()
        }
        _check_extent_file(case, cs, problems)


def _section_item_path(sec: SectionSpec, message: str) -> str:
    """``section.domains[i]`` / ``section.lines[i]`` for an inline feature named in a message."""
    for kind, items in (("domain", sec.domains), ("line", sec.lines)):
        for i, item in enumerate(items or []):
            if message.startswith((f"{kind} '{item.name}'", f"{kind}s '{item.name}'")):
                return f"section.{kind}s[{i}]." + ("polygon" if kind == "domain" else "points")
    return "section.file" if sec.file is not None else "section"


def _section_fix(message: str) -> str:
    low = message.lower()
    if "wkt" in low:
        return "write the geometry as WKT, e.g. POLYGON ((0 0, 10 0, 10 5, 0 0))"
    if "non-finite" in low or "nan" in low:
        return "give a finite number (not NaN or infinity) for every coordinate"
    if "zero area" in low:
        return "give at least 3 non-collinear vertices"
    if "overlap" in low:
        return "make the domains share edges without overlapping (offset or clip one polygon)"
    if "self" in low or "valid" in low or "ring" in low:
        return "redraw the polygon so its outline does not cross itself (order the vertices " \
               "around the outline)"
    if "material" in low:
        return "add the material under materials: or correct the domain's material name"
    if "degree" in low or "metre" in low or "meter" in low:
        return "project the section to metres (x along the slide direction, y up)"
    return "correct the section geometry"


_DEGREE_HINT = (
    "project the section to metres (e.g. UTM, then x along the slide direction, y up); "
    "coordinates in degrees of longitude/latitude are not metres"
)


def _extent_problem(path: str, name: str, width: float, height: float, d_max: float,
                    coords_like_degrees: bool) -> Problem | None:
    if max(width, height) >= d_max:
        return None
    msg = (f"domain '{name}' is {width:.3g} m × {height:.3g} m, smaller than one grain "
           f"(d_max_m = {d_max:g} m)")
    if coords_like_degrees:
        msg += "; the coordinates look like degrees, not metres"
    return Problem(path, msg, _DEGREE_HINT if coords_like_degrees
                   else "enlarge the domain or use smaller grains")


def _check_extent_inline(case: Case, problems: list[Problem]) -> None:
    from slidesim.scene.crosssection import looks_like_degrees

    sec = case.section
    like_deg = looks_like_degrees([p for d in sec.domains or [] for p in d.polygon]
                                  + [p for ln in sec.lines or [] for p in ln.points])
    for i, dom in enumerate(case.section.domains or []):
        mat = case.materials.get(dom.material)
        if mat is None:
            continue
        xs = [p[0] for p in dom.polygon]
        ys = [p[1] for p in dom.polygon]
        p = _extent_problem(f"section.domains[{i}].polygon", dom.name, max(xs) - min(xs),
                            max(ys) - min(ys), mat.grains.d_max_m, like_deg)
        if p is not None:
            problems.append(p)


def _check_extent_file(case: Case, cs: Any, problems: list[Problem]) -> None:
    from slidesim.scene.crosssection import looks_like_degrees

    like_deg = looks_like_degrees(cs._all_coordinates())
    polygons = _names_and_attr(getattr(cs, "domains", None), "polygon")
    for name, poly in polygons.items():
        mat = case.materials.get(case._domain_materials.get(name, ""))
        bounds = getattr(poly, "bounds", None)
        if mat is None or bounds is None or len(bounds) != 4:
            continue
        x0, y0, x1, y1 = bounds
        p = _extent_problem("section", name, x1 - x0, y1 - y0, mat.grains.d_max_m, like_deg)
        if p is not None:
            problems.append(p)


def _check_materials(case: Case, problems: list[Problem]) -> None:
    for name, mat in case.materials.items():
        g = mat.grains
        base = f"materials.{name}.grains"
        if g.d_min_m >= g.d_max_m:
            problems.append(Problem(f"{base}.d_min_m",
                                    f"d_min_m ({g.d_min_m:g} m) must be smaller than d_max_m "
                                    f"({g.d_max_m:g} m)",
                                    "give d_min_m < d_max_m (swap them if inverted)"))
        if g.law == "sieve" and not g.sieve:
            problems.append(Problem(f"{base}.sieve", "law: sieve needs a sieve table",
                                    "add sieve: [[d_m, fraction_passing], ...] or use law: "
                                    "uniform_volume"))
        if g.law != "sieve" and g.sieve:
            problems.append(Problem(f"{base}.sieve", f"a sieve table is given with law: {g.law}",
                                    "set law: sieve, or remove the table"))
        if g.law == "sieve" and g.sieve:
            ds = [row[0] for row in g.sieve]
            fs = [row[1] for row in g.sieve]
            if any(b <= a for a, b in zip(ds, ds[1:])) or any(b < a for a, b in zip(fs, fs[1:])):
                problems.append(Problem(f"{base}.sieve", "diameters must increase and fractions "
                                        "must not decrease", "sort the table by diameter"))
            if not (math.isclose(ds[0], g.d_min_m) and math.isclose(ds[-1], g.d_max_m)
                    and fs[0] == 0 and math.isclose(fs[-1], 1.0)):
                problems.append(Problem(f"{base}.sieve",
                                        "the table must run from [d_min_m, 0] to [d_max_m, 1]",
                                        "start at d_min_m with 0 and end at d_max_m with 1"))


def _known_names_text(case: Case) -> str:
    return (f"known domains: {', '.join(case._domain_materials) or '(none)'}; "
            f"known lines: {', '.join(case._line_roles) or '(none)'}")


NAME_PATTERN = re.compile(r"^\w[\w.+-]*$")
"""Names of domains, lines and materials: they become HDF5 group names, VTK field names and
parts of file names, so a letter, digit or _ first, then those and . + - (no /, spaces, or
control characters)."""


def _check_name_text(case: Case, problems: list[Problem]) -> None:
    where = [(f"materials.{m}", m, "material") for m in case.materials]
    sec = case.section
    for i, dom in enumerate(sec.domains or []):
        where.append((f"section.domains[{i}].name", dom.name, "domain"))
    for i, line in enumerate(sec.lines or []):
        where.append((f"section.lines[{i}].name", line.name, "line"))
    if sec.file is not None:
        where += [("section.file", n, "domain") for n in case._domain_materials]
        where += [("section.file", n, "line") for n in case._line_roles]
    for path, name, kind in where:
        if len(name) > 64 or not NAME_PATTERN.match(name):
            problems.append(Problem(path, f"{kind} name {name!r} cannot be used: names become "
                                    "HDF5 groups and file names",
                                    "use at most 64 letters, digits and _ . + - , starting with "
                                    "a letter, digit or _ (e.g. " +
                                    repr(re.sub(r"[^\w.+-]", "_", name).lstrip(".+-")[:64] or "L1")
                                    + ")"))


def _check_names(case: Case, problems: list[Problem]) -> None:
    _check_name_text(case, problems)
    domains = case._domain_materials
    lines = case._line_roles
    everything = list(domains) + list(lines)
    for name, spec in case.lines.items():
        path = f"lines.{name}"
        if name not in lines:
            problems.append(Problem(path, f"unknown name '{name}' in lines; known lines: "
                                    f"{', '.join(lines) or '(none)'}",
                                    f"use a line of the section{_closest(name, list(lines))}"))
            continue
        if spec.role is not None and spec.role != lines[name]:
            problems.append(Problem(f"{path}.role", f"role '{spec.role}' differs from the "
                                    f"section's role '{lines[name]}'",
                                    "remove the role here or make both agree"))
        sw = spec.slip_weakening
        if sw is not None:
            mu_0 = spec.mu_s if sw.mu_0 is None else sw.mu_0
            if sw.mu_c > mu_0:
                problems.append(Problem(f"{path}.slip_weakening.mu_c",
                                        f"mu_c ({sw.mu_c:g}) exceeds mu_0 ({mu_0:g}): that is "
                                        "strengthening", "give mu_c ≤ mu_0"))
    seen_pairs: dict[frozenset[str], int] = {}
    for i, inter in enumerate(case.interactions):
        path = f"interactions[{i}].between"
        bad = False
        for name in inter.between:
            if name not in domains and name not in lines:
                problems.append(Problem(path, f"unknown name '{name}' in {path}; "
                                        f"{_known_names_text(case)}",
                                        f"use a domain or line name{_closest(name, everything)}"))
                bad = True
        if bad:
            continue
        a, b = inter.between
        if a in lines and b in lines:
            problems.append(Problem(path, f"'{a}' and '{b}' are both lines; lines do not touch "
                                    "each other", "pair a line with a domain, or two domains"))
        if a in lines and a == b:
            continue
        pair = frozenset(inter.between)
        if pair in seen_pairs:
            problems.append(Problem(path, f"the pair {a}–{b} is already set in "
                                    f"interactions[{seen_pairs[pair]}]", "merge the two entries"))
        seen_pairs.setdefault(pair, i)
        if inter.mu_s is None and inter.mu_r is None and inter.sigma_a_n_m is None:
            problems.append(Problem(f"interactions[{i}]", "no parameter to override",
                                    "give mu_s, mu_r and/or sigma_a_n_m, or remove the entry"))


def _check_triggers(case: Case, problems: list[Problem]) -> None:
    lines = case._line_roles
    wt = case.triggers.water_table
    if wt is not None:
        base = "triggers.water_table"
        if wt.line is not None:
            if wt.line not in lines:
                problems.append(Problem(f"{base}.line", f"unknown name '{wt.line}' in {base}.line; "
                                        f"known lines: {', '.join(lines) or '(none)'}",
                                        f"use a line of the section{_closest(wt.line, list(lines))}"))
        elif "rupture_surface" not in lines.values():
            problems.append(Problem(base, "a water table needs a line with role rupture_surface "
                                    f"(lines: {', '.join(f'{k} ({v})' for k, v in lines.items())})",
                                    "give the sliding surface role: rupture_surface in the "
                                    "section, or name the reference line in "
                                    "triggers.water_table.line"))
        if wt.dip_deg is not None and wt.polyline is not None:
            problems.append(Problem(base, "both dip_deg and polyline are given",
                                    "keep one of them (neither: parallel to the bedding)"))
        if wt.polyline is not None and len(wt.polyline) < 2:
            problems.append(Problem(f"{base}.polyline", "needs at least 2 points",
                                    "give [[x, y], [x, y], ...] in metres"))
        if (wt.rise_rate_m_s is None) == (wt.schedule is None):
            problems.append(Problem(base, "give exactly one of rise_rate_m_s and schedule",
                                    "e.g. rise_rate_m_s: 0.25 with final_height_m: 40"))
        if wt.rise_rate_m_s is not None and wt.final_height_m is None:
            problems.append(Problem(f"{base}.final_height_m", "required with rise_rate_m_s",
                                    "add final_height_m: the height where the rise stops (m)"))
        if wt.schedule is not None:
            ts = [row[0] for row in wt.schedule]
            hs = [row[1] for row in wt.schedule]
            if not wt.schedule:
                problems.append(Problem(f"{base}.schedule", "empty", "give [[t, h], ...]"))
            elif any(b <= a for a, b in zip(ts, ts[1:])) or ts[0] < 0:
                problems.append(Problem(f"{base}.schedule", "times must start at ≥ 0 s and "
                                        "increase", "sort the rows by time"))
            elif any(h < 0 for h in hs):
                problems.append(Problem(f"{base}.schedule", "heights must be ≥ 0 m",
                                        "give heights in metres above the reference line"))
            elif wt.final_height_m is not None and not math.isclose(wt.final_height_m, hs[-1]):
                problems.append(Problem(f"{base}.final_height_m",
                                        f"{wt.final_height_m:g} m differs from the schedule's last "
                                        f"height {hs[-1]:g} m", "remove final_height_m"))
    sm = case.triggers.seismic
    if sm is not None:
        path = case.path_of(sm.accelerogram)
        if not path.is_file():
            problems.append(Problem("triggers.seismic.accelerogram", f"file not found: {path}",
                                    "give a CSV (t, a_x, a_y) relative to the case file"))
        else:
            from slidesim.errors import InputError
            from slidesim.loads.seismic import read_accelerogram

            try:  # the parser the run uses, so that what check accepts, run reads
                read_accelerogram(path)
            except InputError as exc:
                problems.append(Problem("triggers.seismic.accelerogram", str(exc),
                                        "give rows of three numbers t (s), a_x, a_y (m/s²), "
                                        "times increasing; separators , ; or blanks"))
    er = case.triggers.erosion
    if er is not None and er.line not in lines:
        problems.append(Problem("triggers.erosion.line", f"unknown name '{er.line}' in "
                                f"triggers.erosion.line; known lines: {', '.join(lines) or '(none)'}",
                                f"use a line of the section{_closest(er.line, list(lines))}"))
    elif er is not None and case._cross_section is not None:
        _check_erosion_reach(case, problems)


def _check_erosion_reach(case: Case, problems: list[Problem]) -> None:
    """The erosion window must sweep some granular domain, or it would remove nothing."""
    import shapely
    from shapely import ops

    er = case.triggers.erosion
    line = shapely.LineString(case._cross_section.line(er.line).points)
    if er.start_m >= line.length:
        problems.append(Problem("triggers.erosion.start_m", f"{er.start_m:g} m is beyond the end "
                                f"of line '{er.line}' ({line.length:.6g} m long): the window "
                                "would remove nothing", f"give start_m < {line.length:.6g} m"))
        return
    from slidesim.loads.erosion import case_thickness

    thickness = case_thickness(case)  # the band the run's window erodes
    swept = shapely.buffer(ops.substring(line, er.start_m, line.length), thickness,
                           single_sided=True)
    domains = shapely.union_all([d.polygon for d in case._cross_section.domains])
    if shapely.intersection(swept, domains).area <= 1e-3 * thickness**2:  # slivers along an edge
        problems.append(Problem("triggers.erosion", f"the window along '{er.line}' from "
                                f"{er.start_m:g} m sweeps no domain (it removes disks within "
                                f"{thickness:g} m on the line's left side): it would remove "
                                "nothing", "choose a line the domains rest on, or a start_m "
                                "before the grains"))


def max_time_step(case: Case) -> tuple[float, float, str]:
    """(dt_max in s, r_min in m, material) of the Δt criterion dt ≤ 0.05·sqrt(r_min/g)."""
    name, mat = min(case.materials.items(), key=lambda kv: kv[1].grains.d_min_m)
    r_min = 0.5 * mat.grains.d_min_m
    return DT_SAFETY * math.sqrt(r_min / GRAVITY_M_S2), r_min, name


def _check_solver_run(case: Case, problems: list[Problem]) -> None:
    dt_max, r_min, name = max_time_step(case)
    dt = case.solver.dt_s
    if dt > dt_max:
        problems.append(Problem(
            "solver.dt_s",
            f"Δt = {dt:g} s is too large for the smallest radius r_min = {r_min:g} m (material "
            f"'{name}'): over one step g·Δt² and g·Δt must stay small versus r_min, so "
            f"Δt ≤ 0.05·sqrt(r_min/g) = {dt_max:.3g} s",
            f"set solver.dt_s ≤ {dt_max:.3g}",
        ))
    adaptive = case.solver.adaptive
    if adaptive is not None and not dt <= adaptive.dt_max_s <= dt_max:
        problems.append(Problem(
            "solver.adaptive.dt_max_s",
            f"{adaptive.dt_max_s:g} s must lie between solver.dt_s ({dt:g} s) and the "
            f"stability bound 0.05·sqrt(r_min/g) = {dt_max:.3g} s (r_min = {r_min:g} m)",
            f"set dt_max_s between {dt:g} and {dt_max:.3g}",
        ))
    if case.solver.method == "mprgp" and case.solver.convergence != "max_velocity_change":
        problems.append(Problem(
            "solver.method",
            "mprgp stops on the largest contact-law violation in m/s, not on "
            f"{case.solver.convergence}",
            "set solver.convergence: max_velocity_change (tolerance in m/s) or use "
            "method gauss_seidel",
        ))
    if case.solver.relative_tolerance > 0 and case.solver.convergence not in (
            "max_velocity_change", "rms_velocity_change"):
        problems.append(Problem(
            "solver.relative_tolerance",
            f"a fraction of the disks' speed, but convergence {case.solver.convergence} is "
            "not measured in m/s",
            "set solver.convergence: rms_velocity_change (or max_velocity_change), or remove "
            "relative_tolerance",
        ))
    if case.solver.method == "mprgp" and case.solver.acceleration != "none":
        problems.append(Problem(
            "solver.acceleration",
            "anderson accelerates the Gauss–Seidel sweeps; mprgp is a conjugate gradient "
            "already",
            "set solver.acceleration: none, or method gauss_seidel / coloured_gauss_seidel",
        ))
    if case.solver.min_sweeps > case.solver.max_sweeps:
        problems.append(Problem(
            "solver.min_sweeps",
            f"min_sweeps = {case.solver.min_sweeps} exceeds max_sweeps = "
            f"{case.solver.max_sweeps}",
            f"set solver.min_sweeps ≤ {case.solver.max_sweeps} or raise solver.max_sweeps",
        ))
    relax_dt = case.run.preparation.relaxation.dt_s
    if relax_dt is not None and relax_dt > dt_max:
        problems.append(Problem(
            "run.preparation.relaxation.dt_s",
            f"Δt = {relax_dt:g} s is too large for the smallest radius r_min = {r_min:g} m: "
            f"Δt ≤ 0.05·sqrt(r_min/g) = {dt_max:.3g} s",
            f"set run.preparation.relaxation.dt_s ≤ {dt_max:.3g}",
        ))
    cement = case.run.preparation.relaxation.cement_lines_at_rest
    for i, name in enumerate(cement or []):
        if name not in case.lines:
            problems.append(Problem(
                f"run.preparation.relaxation.cement_lines_at_rest[{i}]",
                f"unknown line '{name}'; lines with a strength: {', '.join(case.lines) or '(none)'}",
                f"use a name of the lines section{_closest(name, list(case.lines))}"))
        elif not case.lines[name].sigma_a_n_m > 0:
            problems.append(Problem(
                f"run.preparation.relaxation.cement_lines_at_rest[{i}]",
                f"line '{name}' has sigma_a_n_m = 0: it has no cohesion to form",
                f"remove '{name}' or give lines.{name}.sigma_a_n_m > 0"))
    if cement is not None and case.run.preparation.relaxation.method != "creep":
        problems.append(Problem("run.preparation.relaxation.cement_lines_at_rest",
                                "only used by method: creep",
                                "set method: creep or remove cement_lines_at_rest"))
    run = case.run
    if run.duration_s is None and run.stop is None:
        problems.append(Problem("run", "no end: neither duration_s nor stop",
                                "add duration_s: SECONDS and/or stop: {kinetic_energy_j: ...}"))
    if run.stop is not None and run.stop.kinetic_energy_j is None and run.stop.max_velocity_m_s is None:
        problems.append(Problem("run.stop", "no criterion", "give kinetic_energy_j and/or "
                                "max_velocity_m_s"))
    if run.duration_s is not None and run.output_interval_s > run.duration_s:
        problems.append(Problem("run.output_interval_s", f"{run.output_interval_s:g} s is longer "
                                f"than the run ({run.duration_s:g} s)",
                                "use an output interval shorter than duration_s"))


def _cross_check(case: Case) -> list[Problem]:
    problems: list[Problem] = []
    _check_materials(case, problems)
    _check_solver_run(case, problems)
    _check_section(case, problems)
    if case._line_roles or case._domain_materials:  # names known (else the section failed)
        _check_names(case, problems)
        _check_triggers(case, problems)
    if not problems and case._cross_section is not None:
        from slidesim.scene.size_estimate import estimate, size_problem

        case._size = estimate(case)
        too_big = size_problem(case, case._size)
        if too_big:
            problems.append(Problem(*too_big))
    return problems


# --------------------------------------------------------------------------------------------
# cache key
# --------------------------------------------------------------------------------------------

CACHE_PARTS = ("deposited", "relaxed")
"""The cached states of a scene: the deposited packing, and the packing relaxed under gravity."""


def _section_fingerprint(case: Case) -> dict[str, Any]:
    """The section's geometry as loaded (names, materials, roles, coordinates), not its path."""
    cs = case.cross_section
    if cs is not None and hasattr(cs, "domains") and hasattr(cs, "lines"):
        import shapely

        return {
            "domains": [
                {"name": d.name, "material": d.material,
                 "rings": [shapely.get_coordinates(r).tolist()
                           for r in (d.polygon.exterior, *d.polygon.interiors)]}
                for d in cs.domains
            ],
            "lines": [{"name": ln.name, "role": ln.role,
                       "points": [[float(x), float(y)] for x, y in ln.points]} for ln in cs.lines],
        }
    sec = case.section
    if sec.file is not None:
        data = case.path_of(sec.file).read_bytes()
        return {"file_sha256": hashlib.sha256(data).hexdigest(), "suffix": Path(sec.file).suffix}
    return sec.model_dump(mode="json", exclude_none=True)


def case_cache_key(case: Case, part: str = "relaxed") -> str:
    """sha256 of the canonical JSON of what builds a scene state (``part`` in CACHE_PARTS).

    ``deposited``: section geometry (file content, not its path), materials, deposition settings
    and seed. ``relaxed`` adds the relaxation criterion, the solver and the lines' and pairs'
    contact parameters (the relaxation runs in the box of lines). Run duration, triggers, output
    and stop criteria do not enter.
    """
    if part not in CACHE_PARTS:
        raise ValueError(f"unknown cache part {part!r}; expected one of {CACHE_PARTS}")
    resolved = case.resolved()
    content: dict[str, Any] = {
        "format": CACHE_FORMAT,
        "version": __version__,
        "part": part,
        "section": _section_fingerprint(case),
        "materials": resolved["materials"],
        "deposition": resolved["run"]["preparation"]["deposition"],
    }
    if part == "relaxed":
        relaxation = dict(resolved["run"]["preparation"]["relaxation"])
        relaxation.pop("allow_unrelaxed")  # what the run does with the scene, not how it is made
        content["relaxation"] = relaxation
        solver = dict(resolved["solver"])
        solver.pop("adaptive")  # the run's steps: the preparation always steps dt_s
        content["solver"] = solver
        content["lines"] = resolved["lines"]
        content["interactions"] = resolved["interactions"]
    return canonical_sha256(content)


def canonical_sha256(content: Any) -> str:
    """sha256 (hex) of the canonical JSON of ``content``: keys sorted, no spaces, ASCII."""
    canonical = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()
