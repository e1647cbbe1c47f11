"""The whole case file (:class:`Case`): its sections, what validation learnt about the section
(its names, roles and notes; the geometry itself is the
:class:`~slidesim.case.loaded.LoadedCase`'s), and the resolved views (lines, pairs, the case
with every default filled in)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field, PrivateAttr

from slidesim.case.base import _Strict
from slidesim.case.materials import (BondSpec, GrainsSpec, InteractionSpec, LineSpec,
                                     LineStrengthSpec, MaterialSpec, ResidualSpec,
                                     SlipWeakeningSpec, StrengthSpec)
from slidesim.case.section_spec import DomainSpec, SectionLineSpec, SectionSpec
from slidesim.case.settings import (AdaptiveStepSpec, DepositionSpec, PreparationSpec,
                                    RelaxationSpec, RunSpec, SolverSpec, StopSpec)
from slidesim.case.triggers import ErosionSpec, SeismicSpec, TriggersSpec, WaterTableSpec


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
    _domain_materials: dict[str, str] = PrivateAttr(default_factory=dict)
    _line_roles: dict[str, str] = PrivateAttr(default_factory=dict)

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
                w["line"] = wt.reference_line(self._line_roles)
            if wt.final_height_m is None:
                w["final_height_m"] = wt.end_height_m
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
