"""The water-table spec read once: its reference line, its form and the height where its
rise stops, as the trigger, the load, the resolved case and the limit-equilibrium estimate
use them."""

from __future__ import annotations

import pytest

from slidesim.case.triggers import WaterTableSpec

ROLES = {"HS": "wall", "SR": "rupture_surface", "BF": "buttress", "SR2": "rupture_surface"}


def test_reference_line_is_the_named_one_else_the_first_rupture_surface():
    assert WaterTableSpec(rise_rate_m_s=0.1, final_height_m=5).reference_line(ROLES) == "SR"
    assert WaterTableSpec(line="BF").reference_line(ROLES) == "BF"
    assert WaterTableSpec().reference_line({"HS": "wall"}) is None


@pytest.mark.parametrize("fields, form", [
    ({}, "parallel"), ({"dip_deg": 12.0}, "dip"),
    ({"polyline": [[0.0, 0.0], [10.0, -2.0]]}, "polyline"),
    ({"polyline": [[0.0, 0.0], [10.0, -2.0]], "dip_deg": 12.0}, "polyline"),  # refused by check
])
def test_form(fields, form):
    assert WaterTableSpec(**fields).form == form


@pytest.mark.parametrize("fields, height", [
    ({"rise_rate_m_s": 0.1, "final_height_m": 30.0}, 30.0),
    ({"schedule": [[0.0, 0.0], [10.0, 4.0], [20.0, 6.5]]}, 6.5),
    ({"schedule": [[0.0, 0.0], [20.0, 6.5]], "final_height_m": 6.5}, 6.5),
    ({"rise_rate_m_s": 0.1}, None),
])
def test_end_height(fields, height):
    assert WaterTableSpec(**fields).end_height_m == height


def test_the_resolved_case_and_the_load_read_the_same_reference_line(tmp_path):
    """quick.yaml's section with a scheduled table measured from its rupture surface."""
    import shutil
    from pathlib import Path

    import numpy as np

    from slidesim.case import parse_case
    from slidesim.loads.water_table import PlaneTable, WaterTable
    from slidesim.yaml_input import load_yaml

    path = Path(__file__).resolve().parents[2] / "cases" / "jiufengershan" / "quick.yaml"
    data = load_yaml(path.read_text())
    data["triggers"]["water_table"] = {"schedule": [[0, 0], [10, 3]]}
    shutil.copy(path.parent / "section.geojson", tmp_path / "section.geojson")
    loaded = parse_case(data, base_dir=tmp_path)
    resolved = loaded.case.resolved()["triggers"]["water_table"]
    assert resolved["line"] == "SR" and resolved["final_height_m"] == 3
    table = WaterTable.from_case(loaded.case, loaded.section)
    sr = np.asarray(loaded.section.line("SR").points, float)
    assert table.geometry == PlaneTable.parallel_to(sr)
