"""Strength targets in case files (slidesim.strength_targets, MaterialSpec/LineSpec.strength):
a target the bundled table reaches maps to its parameters; one it does not reach is refused
with the nearest values; giving both a target and different contact parameters is an error."""

import json
import math

import pytest
import yaml
from click.testing import CliRunner

from slidesim.calibration import DEFAULT_TABLE, calibrate, load_table
from slidesim.case import CaseError, load_case
from slidesim.cli_check import check_command
from slidesim.strength_targets import StrengthTargetError, line_parameters, material_parameters

# a target inside the bundled table (point μ_s 0.3, μ_r 0.1, σ_a 100 kN/m gives 35.6°, 23 kN/m)
PHI, C_KPA = 36.0, 20.0

CASE = """
section:
  domains:
    - {name: rock, material: rock, polygon: [[0, 0], [40, 0], [40, 20], [0, 20]]}
  lines:
    - {name: floor, role: wall, points: [[-5, 0], [45, 0]]}
materials:
  rock:
    grains: {d_min_m: 2.0, d_max_m: 4.0}
MATERIAL
lines:
  floor:
LINE
run:
  duration_s: 1.0
"""


def _case(tmp_path, material: str, line: str = "    mu_s: 0.3"):
    path = tmp_path / "case.yaml"
    path.write_text(CASE.replace("MATERIAL", material).replace("LINE", line))
    return path


def test_material_target_maps_to_the_tables_parameters():
    mapping = material_parameters(PHI, C_KPA)
    direct = calibrate(load_table(DEFAULT_TABLE), PHI, C_KPA * 1e3)
    assert (mapping.mu_s, mapping.mu_r, mapping.sigma_a_n_m) == pytest.approx(
        (direct.parameters["mu_s"], direct.parameters["mu_r"], direct.parameters["sigma_a_pa"]))
    assert abs(mapping.predicted["phi_peak_deg"] - PHI) <= 1.0
    assert abs(mapping.predicted["cohesion_pa"] - C_KPA * 1e3) <= 0.1 * C_KPA * 1e3


def test_unreachable_target_is_refused_with_the_nearest_values():
    # table 5.1's rock (38.5°, 88 kN/m): the bundled table's c stops at ≈ 46 kN/m
    with pytest.raises(StrengthTargetError) as err:
        material_parameters(38.5, 88.0)
    text = str(err.value)
    assert "nearest it reaches" in text and "fix:" in text and "kPa" in text


def test_line_target_follows_eqs_5_1_to_5_4():
    mu_s, sigma_a = line_parameters(30.0, 50.0)
    assert mu_s == pytest.approx(math.tan(math.radians(30.0)))
    assert sigma_a * mu_s == pytest.approx(50e3)  # c = σ_a tan φ*
    assert line_parameters(20.0, 0.0)[1] == 0.0
    with pytest.raises(StrengthTargetError, match="phi_deg > 0"):
        line_parameters(0.0, 10.0)


def test_case_with_strength_targets_resolves_to_contact_parameters(tmp_path):
    path = _case(tmp_path, f"    strength: {{phi_peak_deg: {PHI}, c_peak_kpa: {C_KPA}}}",
                 "    strength: {phi_deg: 25.0, c_kpa: 10.0}")
    case = load_case(path).case
    rock = case.materials["rock"]
    mapping = material_parameters(PHI, C_KPA)
    assert (rock.mu_s, rock.mu_r, rock.sigma_a_n_m) == (mapping.mu_s, mapping.mu_r,
                                                        mapping.sigma_a_n_m)
    floor = case.lines["floor"]
    assert floor.mu_s == pytest.approx(math.tan(math.radians(25.0)))
    assert floor.sigma_a_n_m == pytest.approx(10e3 / floor.mu_s)
    # the resolved case (what check prints) loads again to the same parameters
    again = tmp_path / "again.yaml"
    resolved = case.resolved()
    resolved["section"] = yaml.safe_load(path.read_text())["section"]
    again.write_text(yaml.safe_dump(resolved, allow_unicode=True))
    assert load_case(again).case.materials["rock"].mu_s == rock.mu_s


@pytest.mark.parametrize("material, words", [
    (f"    strength: {{phi_peak_deg: {PHI}, c_peak_kpa: {C_KPA}}}\n    mu_s: 0.9",
     ["materials.rock", "both strength and mu_s", "fix:"]),
    ("    strength: {phi_peak_deg: 38.5, c_peak_kpa: 88}",
     ["materials.rock", "nearest it reaches", "fix:"]),
    ("    mu_r: 0.1", ["materials.rock", "mu_s is required", "strength"]),
    ("    strength: {phi_peak_deg: 95, c_peak_kpa: 10}", ["phi_peak_deg"]),
])
def test_bad_strength_targets_name_the_field(tmp_path, material, words):
    with pytest.raises(CaseError) as err:
        load_case(_case(tmp_path, material))
    for word in words:
        assert word in str(err.value), str(err.value)


def test_check_prints_the_mapping(tmp_path):
    path = _case(tmp_path, f"    strength: {{phi_peak_deg: {PHI}, c_peak_kpa: {C_KPA}}}")
    text = CliRunner().invoke(check_command, [str(path)])
    assert text.exit_code == 0, text.output
    assert "strength target of rock" in text.output and "the table predicts" in text.output
    out = CliRunner().invoke(check_command, [str(path), "--json"])
    data = json.loads(out.output)
    assert data["strength_targets"]["rock"]["mu_s"] == pytest.approx(data["materials"]["rock"]["mu_s"])
