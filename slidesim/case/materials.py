"""Materials, pair overrides and the strength of named lines (SPEC §1, §3); strength targets
mapped to contact parameters (docs/calibration.md)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, PrivateAttr, model_validator

from slidesim.case.base import LineRole, _Strict
from slidesim.strict_types import Number
from slidesim.strength_targets import (StrengthTargetError, line_parameters,
                                       material_parameters)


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
