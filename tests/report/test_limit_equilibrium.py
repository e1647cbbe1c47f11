import math
from pathlib import Path

import numpy as np
import pytest

from slidesim.case import load_case
from slidesim.report.limit_equilibrium import (
    TABLE_5_1_MATERIAL,
    SlabGeometry,
    Strength,
    Strengths,
    critical_water_height,
    factor_of_safety,
)
from slidesim.yaml_input import load_yaml


@pytest.fixture(scope="module")
def loaded():
    """quick.yaml, loaded, with every cemented line cemented by the preparation (SR and BF at
    their peak strengths; the bundled file leaves SR at its residual strength)."""

    from slidesim.case import parse_case

    path = Path("cases/jiufengershan/quick.yaml")
    data = load_yaml(path.read_text())
    data["run"]["preparation"]["relaxation"].pop("cement_lines_at_rest", None)
    return parse_case(data, base_dir=path.parent)


def test_dry_infinite_slope():
    geometry = SlabGeometry(dip_deg=30.0, length=1000.0, thickness=20.0)
    strengths = Strengths(Strength(35.0, 0.0))
    fs = factor_of_safety(0.0, geometry, strengths)
    assert fs.factor_of_safety == pytest.approx(math.tan(math.radians(35)) / math.tan(math.radians(30)))
    assert float(fs) == fs.factor_of_safety and "FS" in str(fs)


def test_submerged_infinite_slope_uses_dem_buoyancy():
    g = SlabGeometry(dip_deg=30.0, length=1000.0, thickness=20.0)
    s = Strengths(Strength(35.0, 0.0))
    fs = factor_of_safety(10.0, g, s).factor_of_safety
    theta = math.radians(30)
    gamma = g.unit_weight
    expected = ((gamma * 20 - g.solid_fraction * g.gamma_w * 10) * math.cos(theta)
                * math.tan(math.radians(35))) / (gamma * 20 * math.sin(theta))
    assert fs == pytest.approx(expected)


def test_geometry_and_strengths_from_case(loaded):
    g = SlabGeometry.from_case(loaded.case, loaded.section)
    assert g.dip_deg == pytest.approx(21.0, abs=1e-3)
    assert g.length == pytest.approx(1499.6, abs=0.1)
    assert g.thickness == pytest.approx(50.0, abs=1e-6)
    assert g.buttress_deg == pytest.approx(61.6, abs=0.05)
    s = Strengths.from_case(loaded.case)
    assert s.rupture.phi_deg == pytest.approx(16.7, abs=0.01)
    assert s.rupture.cohesion == pytest.approx(30e3, rel=1e-3)  # table 5.2 peak
    assert s.buttress.phi_deg == pytest.approx(35.0, abs=0.01)
    assert s.buttress.cohesion == pytest.approx(70e3, rel=1e-3)
    assert s.material == TABLE_5_1_MATERIAL


def test_fs_decreases_with_water_and_is_one_at_the_critical_height(loaded):
    g, s = SlabGeometry.from_case(loaded.case, loaded.section), Strengths.from_case(loaded.case)
    fs = [factor_of_safety(h, g, s).factor_of_safety for h in np.linspace(0, 50, 11)]
    assert np.all(np.diff(fs) < 0)
    crit = critical_water_height(g, s)
    assert crit.height is not None and 0 < crit.height < 50
    assert factor_of_safety(crit.height, g, s).factor_of_safety == pytest.approx(1.0, abs=1e-6)
    assert "critical water height" in str(crit)


def test_buttress_sliding_and_self_locking():
    strengths = Strengths(Strength(16.7, 0.0), Strength(35.0, 70e3))
    steep = SlabGeometry(21.0, 1500.0, 50.0, buttress_deg=61.6)
    res = factor_of_safety(0.0, steep, strengths)
    assert math.isinf(res.toe_capacity) and "self-locking" in res.toe_mechanism
    gentle = SlabGeometry(21.0, 1500.0, 50.0, buttress_deg=30.0)
    res = factor_of_safety(0.0, gentle, strengths)
    assert 0 < res.toe_capacity < math.inf and res.toe_mechanism == "BF sliding"
    # wedge equilibrium check: along and across BF with the capacity as thrust
    theta, beta = math.radians(21), math.radians(30)
    gamma = gentle.unit_weight
    w = gamma * 0.5 * 50**2 / math.tan(beta)
    P = res.toe_capacity
    b, m = np.array([math.cos(beta), math.sin(beta)]), np.array([-math.sin(beta), math.cos(beta)])
    gdir = np.array([math.sin(theta), -math.cos(theta)])
    S = P * b[0] + w * gdir @ b
    N = -(P * m[0] + w * gdir @ m)
    assert S == pytest.approx(70e3 * 50 / math.sin(beta) + N * math.tan(math.radians(35)))


def test_no_critical_height_when_always_stable():
    g = SlabGeometry(dip_deg=10.0, length=100.0, thickness=10.0)
    crit = critical_water_height(g, Strengths(Strength(40.0, 0.0)))
    assert crit.height is None and crit.fs_max_height > 1 and "no critical" in str(crit)


def test_dem_comparison_with_a_given_toe(loaded):
    """A given toe capacity replaces the toe mechanisms: given the model's own dry toe
    capacity, the critical height is that of a constant toe; given more, failure needs more
    water; at the critical height SR + toe balance the driving force exactly."""
    from dataclasses import replace

    from slidesim.report.le_comparison import dem_comparison

    g, s = SlabGeometry.from_case(loaded.case, loaded.section), Strengths.from_case(loaded.case)
    base = dem_comparison(g, s, g.solid_fraction, None)
    assert base["critical_water_height_dem_toe_m"] is None
    assert base["critical_water_height_m"] == pytest.approx(
        base["critical_water_height_dem_solid_fraction_m"])
    toe = base["toe_capacity_model_n"]
    low = dem_comparison(g, s, g.solid_fraction, toe)["critical_water_height_dem_toe_m"]
    high = dem_comparison(g, s, g.solid_fraction, 1.2 * toe)["critical_water_height_dem_toe_m"]
    assert low is not None and high is not None and high > low
    fs = factor_of_safety(high, g, replace(s, toe_capacity_n=1.2 * toe))
    assert fs.toe_mechanism == "given"
    assert fs.resisting_sr + 1.2 * toe == pytest.approx(fs.driving, rel=1e-6)
    # with the case's toe, the constant-capacity height is bounded by the case's own estimate
    # (the model's toe loses capacity as the water rises: buoyancy in the passive term)
    assert low >= base["critical_water_height_m"] - 1e-6


def test_uncemented_rupture_surface_uses_its_residual_strength():
    uncemented = load_case("cases/jiufengershan/quick.yaml").case   # SR not cemented (residual)
    assert uncemented.run.preparation.relaxation.cement_lines_at_rest == ["BF"]
    sr = Strengths.from_case(uncemented).rupture
    assert sr.cohesion == 0.0 and sr.phi_deg == pytest.approx(16.7045, abs=1e-3)
    assert Strengths.from_case(uncemented).buttress.cohesion > 0      # BF cemented: its peak


def _quick(tmp_path, water=None, sr_points=None):
    """quick.yaml, loaded, with another water table or another SR trace (a copy of its
    section)."""
    import json

    from slidesim.case import parse_case

    path = Path("cases/jiufengershan/quick.yaml")
    data = load_yaml(path.read_text())
    if water is not None:
        data["triggers"]["water_table"] = {**data["triggers"]["water_table"], **water}
    section = json.loads((path.parent / "section.geojson").read_text())
    if sr_points is not None:
        (sr,) = [f for f in section["features"] if f["properties"]["name"] == "SR"]
        sr["geometry"]["coordinates"] = sr_points
    (tmp_path / "section.geojson").write_text(json.dumps(section))
    return parse_case(data, base_dir=tmp_path)


@pytest.mark.parametrize("water, sr_points, words", [
    ({"polyline": [[0.0, 537.4], [700.0, 300.0], [1400.0, 0.0]]}, None,
     "the water table is a polyline"),
    ({"dip_deg": 10.0}, None, "the water table dips 10°"),
    ({"line": "SS"}, None, "measured from line 'SS'"),
    (None, [[0.0, 537.4], [1400.0, 0.0], [1450.0, 0.0]], "SR is a polyline"),
])
def test_estimate_refused_outside_a_planar_sr_and_a_parallel_table(tmp_path, water, sr_points,
                                                                   words):
    from slidesim.report.limit_equilibrium import NotApplicable

    loaded = _quick(tmp_path, water, sr_points)
    with pytest.raises(NotApplicable, match=words):
        SlabGeometry.from_case(loaded.case, loaded.section)


def test_a_table_given_parallel_to_sr_is_accepted(tmp_path):
    dipping, plain = _quick(tmp_path, {"dip_deg": 21.0}), _quick(tmp_path)
    parallel = SlabGeometry.from_case(dipping.case, dipping.section)
    assert parallel == SlabGeometry.from_case(plain.case, plain.section)


def test_run_prints_why_the_estimate_is_missing():
    from slidesim.cli_run import _le_text

    summary = {"critical_water_height_le_m": None,
               "limit_equilibrium_error": "not applicable: the water table is a polyline"}
    text = _le_text(summary, {}, lambda v, unit="", spec=".3g": "—" if v is None else f"{v}")
    assert text.startswith("—") and "not applicable: the water table is a polyline" in text
