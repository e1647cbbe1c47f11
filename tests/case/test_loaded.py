"""A loaded case: the validated Case is pure data (no geometry on it), the cross-section its
validation loaded is the LoadedCase's ``section``."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from slidesim.case import Case, LoadedCase, case_cache_key, load_case, parse_case
from slidesim.case.check_section import _check_section
from slidesim.scene.crosssection import CrossSection

QUICK = Path(__file__).resolve().parents[2] / "cases" / "jiufengershan" / "quick.yaml"


@pytest.fixture(scope="module")
def loaded() -> LoadedCase:
    return load_case(QUICK)


def test_the_case_carries_no_geometry(loaded):
    case = loaded.case
    assert type(case) is Case
    for scene_object in ("cross_section", "size_estimate", "section_notes"):
        assert not hasattr(case, scene_object) and not hasattr(case, f"_{scene_object}")
    private = case.__pydantic_private__ or {}
    assert "_cross_section" not in private and "_size" not in private
    # what validation learnt of the scene sits beside the case
    assert loaded.size is not None and loaded.size.as_dict()
    assert isinstance(loaded.section.notes, list)
    # every field is plain data: the dump validates again to the same fields
    assert Case.model_validate(case.model_dump()).model_dump() == case.model_dump()
    assert Case.model_validate(case.model_dump(mode="json")).model_dump() == case.model_dump()


def test_the_section_is_the_one_validation_loaded(monkeypatch):
    from slidesim.case import loader

    checked = []

    def check_section(case, problems):
        checked.append(_check_section(case, problems))
        return checked[-1]

    monkeypatch.setattr(loader, "_check_section", check_section)
    loaded = load_case(QUICK)
    (section,) = checked
    assert loaded.section is section and isinstance(section, CrossSection)
    assert section.domain_names == list(loaded.case.domain_materials)
    assert section.line_names == list(loaded.case.line_roles)
    # parse_case gives the same pair as load_case
    parsed = parse_case(loaded.case.model_dump(mode="json"), base_dir=loaded.case.base_dir)
    assert isinstance(parsed, LoadedCase) and parsed.case.model_dump() == loaded.case.model_dump()
    assert case_cache_key(parsed) == case_cache_key(loaded)


def test_a_loaded_case_is_frozen(loaded):
    with pytest.raises(dataclasses.FrozenInstanceError):
        loaded.section = None
