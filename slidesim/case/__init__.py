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

The package, one concept per module (everything is importable from ``slidesim.case``):

- the schema: :mod:`~slidesim.case.base` (strict models), :mod:`~slidesim.case.section_spec`,
  :mod:`~slidesim.case.materials` (materials, pairs, lines), :mod:`~slidesim.case.triggers`,
  :mod:`~slidesim.case.settings` (solver, preparation, run), :mod:`~slidesim.case.model`
  (:class:`Case`, :data:`SCHEMA_MODELS`);
- validation: :mod:`~slidesim.case.problems` (:class:`Problem`, :class:`CaseError`),
  :mod:`~slidesim.case.check_section`, :mod:`~slidesim.case.check_fields`,
  :mod:`~slidesim.case.check_triggers`;
- :mod:`~slidesim.case.loader` (:func:`load_case`, :func:`parse_case`), which return a
  :class:`LoadedCase` (:mod:`~slidesim.case.loaded`: the :class:`Case`, pure data, and the
  cross-section its validation loaded), and :mod:`~slidesim.case.cache_key`
  (:func:`case_cache_key`).
"""

from __future__ import annotations

from slidesim.case.base import LineRole, Point
from slidesim.case.cache_key import (CACHE_FORMAT, CACHE_PARTS, canonical_sha256,
                                     case_cache_key)
from slidesim.case.check_fields import NAME_PATTERN, max_time_step
from slidesim.case.loaded import LoadedCase
from slidesim.case.loader import load_case, parse_case
from slidesim.case.materials import (BondSpec, GrainsSpec, InteractionSpec, LineSpec,
                                     LineStrengthSpec, MaterialSpec, ResidualSpec,
                                     SlipWeakeningSpec, StrengthSpec)
from slidesim.case.model import SCHEMA_MODELS, Case
from slidesim.case.problems import CaseError, Problem
from slidesim.case.section_spec import DomainSpec, SectionLineSpec, SectionSpec
from slidesim.case.settings import (DT_SAFETY, AdaptiveStepSpec, DepositionSpec,
                                    PreparationSpec, RelaxationSpec, RunSpec, SolverSpec,
                                    StopSpec)
from slidesim.case.triggers import ErosionSpec, SeismicSpec, TriggersSpec, WaterTableSpec
from slidesim.loads.base import GRAVITY_M_S2

# the private helpers, where code written against the single module finds them
from slidesim.case.base import _Strict  # noqa: F401, E402
from slidesim.case.cache_key import _section_fingerprint  # noqa: F401, E402
from slidesim.case.check_fields import (  # noqa: F401, E402
    _check_materials, _check_name_text, _check_names, _check_solver_run, _known_names_text)
from slidesim.case.check_section import (  # noqa: F401, E402
    _DEGREE_HINT, _check_extent_file, _check_extent_inline, _check_section, _extent_problem,
    _names_and_attr, _section_fix, _section_item_path)
from slidesim.case.check_triggers import _check_triggers  # noqa: F401, E402
from slidesim.case.loader import _cross_check  # noqa: F401, E402
from slidesim.case.materials import _check_against_target, _same  # noqa: F401, E402
from slidesim.case.model import _pair_key  # noqa: F401, E402
from slidesim.case.problems import (  # noqa: F401, E402
    _DIMENSIONLESS, _FIX_HINTS, _UNIT_SUFFIXES, _closest, _fmt_path, _model_at,
    _problem_from_pydantic, _unit_of, _unwrap)

__all__ = [
    "AdaptiveStepSpec", "BondSpec", "CACHE_FORMAT", "CACHE_PARTS", "Case", "CaseError",
    "DT_SAFETY", "DepositionSpec", "DomainSpec", "ErosionSpec", "GRAVITY_M_S2", "GrainsSpec",
    "InteractionSpec", "LineRole", "LineSpec", "LineStrengthSpec", "LoadedCase", "MaterialSpec",
    "NAME_PATTERN", "Point", "PreparationSpec", "Problem", "RelaxationSpec", "ResidualSpec",
    "RunSpec", "SCHEMA_MODELS", "SectionLineSpec", "SectionSpec", "SeismicSpec",
    "SlipWeakeningSpec", "SolverSpec", "StopSpec", "StrengthSpec", "TriggersSpec",
    "WaterTableSpec", "canonical_sha256", "case_cache_key", "load_case", "max_time_step",
    "parse_case",
]
