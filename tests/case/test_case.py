"""Case files: bundled cases, one broken case per error class, `slidesim check`, schema doc, cache key."""

from __future__ import annotations

import copy
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from click.testing import CliRunner

from slidesim.case import (
    CaseError,
    case_cache_key,
    load_case,
    max_time_step,
    parse_case,
)
from slidesim.cli_check import check_command
from slidesim.yaml_input import load_yaml

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "cases"
JIU = CASES / "jiufengershan"
BUNDLED = sorted(JIU.glob("*.yaml"))      # full, quick and their variants


def _raw(path: Path) -> dict:
    return load_yaml(path.read_text())


def _parse(data: dict, base_dir: Path = JIU):
    return parse_case(data, base_dir=base_dir)


# ---------------------------------------------------------------------------- bundled cases
@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_case_loads_and_resolves(path):
    case = load_case(path).case
    assert case.source_text == path.read_text()
    assert list(case.line_roles) == ["SR", "BF", "SS", "HS"]
    assert case.line_roles["SR"] == "rupture_surface"
    assert list(case.domain_materials) == ["L1", "L2", "L3", "L4", "L5"]
    resolved = case.resolved()
    assert Path(resolved["section"]["file"]).is_absolute()
    assert Path(resolved["section"]["file"]).is_file()
    assert resolved["triggers"]["water_table"]["line"] == "SR"
    assert resolved["lines"]["HS"]["role"] == "wall"
    assert resolved["run"]["preparation"]["deposition"]["seed"] is not None
    # The resolved case is itself a valid case (round trip).
    again = _parse(copy.deepcopy(resolved)).case
    assert again.resolved() == resolved


def test_bundled_strengths_follow_tables_5_1_and_5_2():
    case = load_case(JIU / "full.yaml").case
    for mat in case.materials.values():
        assert (mat.mu_s, mat.mu_r, mat.sigma_a_n_m) == (0.3, 0.1, 1.0e5)
        assert (mat.grains.d_min_m, mat.grains.d_max_m) == (1.0, 4.0)
    lines = case.resolved_lines()
    tan = lambda deg: math.tan(math.radians(deg))  # noqa: E731
    assert lines["SR"]["mu_s"] == pytest.approx(tan(16.7), abs=1e-4)
    assert lines["SR"]["sigma_a_n_m"] * lines["SR"]["mu_s"] == pytest.approx(30e3, rel=2e-3)
    assert lines["SR"]["residual"]["sigma_a_n_m"] == 0.0
    assert lines["SR"]["slip_weakening"] == {"mu_0": pytest.approx(tan(16.7), abs=1e-4),
                                             "mu_c": 0.0, "d_c_m": 5.0}
    assert lines["BF"]["mu_s"] == pytest.approx(tan(35.0), abs=1e-4)
    assert lines["BF"]["sigma_a_n_m"] * lines["BF"]["mu_s"] == pytest.approx(70e3, rel=2e-3)
    assert lines["BF"]["residual"]["mu_s"] == pytest.approx(tan(26.6), abs=1e-4)
    assert lines["SS"]["mu_s"] == pytest.approx(tan(11.3), abs=1e-4)
    # Between different layers: same friction, no cohesion (thesis 5.3.2).
    table = case.interaction_table()
    assert table[("L1", "L2")] == {"mu_s": 0.3, "mu_r": 0.1, "sigma_a_n_m": 0.0}
    assert table[("L3", "L3")]["sigma_a_n_m"] == 1.0e5


def _slab_area() -> float:
    data = json.loads((JIU / "section.geojson").read_text())
    return sum(shapely.geometry.shape(f["geometry"]).area for f in data["features"]
               if f["properties"]["kind"] == "domain")


def test_disk_count_estimates():
    """Slab area × 0.84 / mean disk area, mean area = π/4·d_min·d_max for uniform_volume."""
    area = _slab_area()
    assert 75_000 < area < 76_500  # ≈ 1500 m × 50 m
    counts = {}
    for path in BUNDLED:
        g = load_case(path).case.materials["L1"].grains
        counts[path.stem] = area * 0.84 / (math.pi / 4 * g.d_min_m * g.d_max_m)
    assert 19_000 < counts["full"] < 21_500
    assert counts["quick"] <= 2_500
    # Every quick disk fits in a 10 m layer.
    assert load_case(JIU / "quick.yaml").case.materials["L1"].grains.d_max_m < 10.0


def test_bundled_dt_passes_criterion():
    for path in BUNDLED:
        case = load_case(path).case
        dt_max, r_min, _ = max_time_step(case)
        assert case.solver.dt_s <= dt_max
        assert dt_max == pytest.approx(0.05 * math.sqrt(r_min / 9.81))


def test_section_geojson_matches_the_reference_construction():
    """Layers offset normal to SR by 10 m each, closed upslope by HS and downslope by BF."""
    data = json.loads((JIU / "section.geojson").read_text())
    feats = {f["properties"]["name"]: f for f in data["features"]}
    a, b = np.array([0.0, 537.4]), np.array([1400.0, 0.0])
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])
    assert np.linalg.norm(b - a) == pytest.approx(1499.6, abs=0.1)
    assert math.degrees(math.atan2(537.4, 1400.0)) == pytest.approx(21.0, abs=0.01)
    bf0, bf1 = np.array(feats["BF"]["geometry"]["coordinates"])
    np.testing.assert_allclose(bf0, [1400, 0])
    np.testing.assert_allclose(bf1, [1470, 60])
    np.testing.assert_allclose(feats["SS"]["geometry"]["coordinates"],
                               [[1470, 60], [1900, -60], [2700, -60], [3300, 120]])
    hs = np.array(feats["HS"]["geometry"]["coordinates"])
    np.testing.assert_allclose(hs[0], a)
    assert abs((hs[1] - hs[0]) @ t) < 1e-5  # normal to SR
    bf_line = shapely.LineString([bf0, bf1])
    hs_line = shapely.LineString(hs)
    for k in range(5):
        ring = np.array(feats[f"L{k + 1}"]["geometry"]["coordinates"][0][:-1])
        offsets = (ring - a) @ n
        np.testing.assert_allclose(sorted(offsets), [10 * k] * 2 + [10 * (k + 1)] * 2, atol=1e-5)
        # two vertices on HS (upslope end), two on BF (downslope end)
        on_hs = [shapely.distance(shapely.Point(p), hs_line) < 1e-5 for p in ring]
        on_bf = [shapely.distance(shapely.Point(p), bf_line) < 1e-5 for p in ring]
        assert sum(on_hs) == 2 and sum(on_bf) == 2
    # Agrees with slidesim.scene.crosssection.reference_section, where it exists.
    crosssection = pytest.importorskip("slidesim.scene.crosssection")
    if hasattr(crosssection, "reference_section"):
        ref = crosssection.reference_section()
        for dom in ref.domains:
            ours = shapely.geometry.shape(feats[dom.name]["geometry"])
            assert shapely.symmetric_difference(ours, dom.polygon).area < 1e-3


# ---------------------------------------------------------------------------- broken cases
BROKEN = {
    # file stem: substrings every one of which the message must contain
    "unknown_key": ["solver.dt:", "unknown key 'dt'", "fix:", "did you mean 'dt_s'"],
    "negative_friction": ["materials.rock.mu_s:", "≥ 0", "got -0.3", "fix:"],
    "unknown_line_name": ["interactions[0].between:", "unknown name 'SRR' in interactions[0].between",
                          "known lines: SR, BF, SS, HS", "did you mean 'SR'"],
    "dt_too_large": ["solver.dt_s:", "Δt ≤ 0.05·sqrt(r_min/g) = 0.0113 s",
                     "fix: set solver.dt_s ≤ 0.0113"],
    "material_missing": ["section.domains[0].material:", "unknown material 'sandstone'",
                         "fix: add materials.sandstone"],
    "bowtie_polygon": ["section.domains[0].polygon:", "invalid polygon", "Self-intersection",
                       "fix:"],
    "overlapping_domains": ["section.domains[0].polygon:", "'A' and 'B' overlap", "fix:"],
    "degrees_not_metres": ["section:", "degrees", "fix:", "metres"],
    "theta_out_of_range": ["solver.theta:", "[0.5, 1]", "got 0.3", "fix:"],
    "water_table_without_rupture_surface": ["triggers.water_table:", "rupture_surface", "fix:"],
    "grain_sizes_inverted": ["materials.rock.grains.d_min_m:", "smaller than d_max_m", "fix:"],
}


def test_every_broken_case_is_listed():
    assert {p.stem for p in (CASES / "broken").glob("*.yaml")} == set(BROKEN)


@pytest.mark.parametrize("stem", sorted(BROKEN))
def test_broken_case_names_field_and_fix(stem):
    with pytest.raises(CaseError) as info:
        load_case(CASES / "broken" / f"{stem}.yaml")
    text = str(info.value)
    for needle in BROKEN[stem]:
        assert needle in text, f"{needle!r} not in:\n{text}"
    for problem in info.value.problems:
        assert problem.path and problem.message and problem.fix


def test_every_problem_is_reported_at_once():
    data = _raw(JIU / "quick.yaml")
    data["solver"]["dt_s"] = 1.0
    data["materials"]["L2"] = dict(data["materials"]["L2"], grains={"d_min_m": 5, "d_max_m": 4})
    data["interactions"] = [{"between": ["SRR", "L1"], "mu_s": 0.1}]
    data["triggers"]["erosion"] = {"line": "XX", "window_m": 10, "speed_m_s": 1}
    with pytest.raises(CaseError) as info:
        _parse(data)
    paths = {p.path for p in info.value.problems}
    assert {"solver.dt_s", "materials.L2.grains.d_min_m", "interactions[0].between",
            "triggers.erosion.line"} <= paths


@pytest.mark.parametrize(
    "edit, path, needle",
    [
        (lambda d: d["lines"].__setitem__("SRX", {"mu_s": 0.1}), "lines.SRX", "unknown name 'SRX'"),
        (lambda d: d["lines"]["SR"].__setitem__("role", "wall"), "lines.SR.role", "differs"),
        (lambda d: d["triggers"]["water_table"].pop("final_height_m"),
         "triggers.water_table.final_height_m", "required with rise_rate_m_s"),
        (lambda d: d["triggers"]["water_table"].__setitem__("schedule", [[0, 0], [10, 5]]),
         "triggers.water_table", "exactly one of rise_rate_m_s and schedule"),
        (lambda d: d["triggers"].__setitem__("seismic", {"accelerogram": "nope.csv"}),
         "triggers.seismic.accelerogram", "file not found"),
        (lambda d: d["section"].__setitem__("file", "missing.geojson"), "section.file",
         "file not found"),
        (lambda d: d["run"].pop("duration_s") and d["run"].pop("stop"), "run", "no end"),
        (lambda d: d["lines"]["SR"]["slip_weakening"].__setitem__("mu_c", 0.5),
         "lines.SR.slip_weakening.mu_c", "exceeds mu_0"),
        (lambda d: d["solver"].__setitem__("convergence", "max"), "solver.convergence",
         "invalid value 'max'"),
        (lambda d: d["triggers"]["water_table"].__setitem__("final_height_m", "40 m"),
         "triggers.water_table.final_height_m", "expected a number"),
        (lambda d: d["run"]["preparation"]["relaxation"].__setitem__(
            "cement_lines_at_rest", ["BF", "SRR"]),
         "run.preparation.relaxation.cement_lines_at_rest[1]", "unknown line 'SRR'"),
        (lambda d: d["run"]["preparation"]["relaxation"].__setitem__(
            "cement_lines_at_rest", ["SS"]),
         "run.preparation.relaxation.cement_lines_at_rest[0]", "no cohesion to form"),
        (lambda d: d["solver"].update(min_sweeps=300, max_sweeps=200), "solver.min_sweeps",
         "exceeds max_sweeps = 200"),
        (lambda d: d["solver"].update(method="mprgp", convergence="rms_velocity_change"),
         "solver.method",
         "largest contact-law violation in m/s"),
        (lambda d: d["solver"].update(method="mprgp", convergence="max_velocity_change",
                                      acceleration="anderson"), "solver.acceleration",
         "mprgp is a conjugate gradient already"),
    ],
)
def test_more_cross_field_errors(edit, path, needle):
    data = _raw(JIU / "quick.yaml")
    edit(data)
    with pytest.raises(CaseError) as info:
        _parse(data)
    match = [p for p in info.value.problems if p.path == path]
    assert match, str(info.value)
    assert needle in match[0].message, str(info.value)


def test_yaml_syntax_error_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("section: [unclosed\n")
    with pytest.raises(CaseError, match="YAML syntax error"):
        load_case(bad)
    with pytest.raises(CaseError, match="cannot read"):
        load_case(tmp_path / "absent.yaml")


# ---------------------------------------------------------------------------- CLI
def test_check_exit_codes_and_output():
    runner = CliRunner()
    ok = runner.invoke(check_command, [str(JIU / "quick.yaml")])
    assert ok.exit_code == 0, ok.output
    resolved = yaml.safe_load(ok.output)
    assert resolved["solver"]["dt_s"] == 4.0e-3
    assert resolved["lines"]["SR"]["role"] == "rupture_surface"

    as_json = runner.invoke(check_command, [str(JIU / "full.yaml"), "--json"])
    assert as_json.exit_code == 0
    data = json.loads(as_json.stdout)
    assert data["materials"]["L1"]["grains"]["d_max_m"] == 4.0

    bad = runner.invoke(check_command, [str(CASES / "broken" / "unknown_line_name.yaml")])
    assert bad.exit_code == 2
    assert "unknown name 'SRR'" in bad.output  # CliRunner mixes stderr in by default

    bad_json = runner.invoke(check_command, [str(CASES / "broken" / "dt_too_large.yaml"), "--json"])
    assert bad_json.exit_code == 2
    report = json.loads(bad_json.stdout)
    assert report["valid"] is False
    assert report["errors"][0]["path"] == "solver.dt_s"
    assert "solver.dt_s" in report["errors"][0]["fix"]

    missing = runner.invoke(check_command, ["does-not-exist.yaml"])
    assert missing.exit_code == 2


# ---------------------------------------------------------------------------- schema doc
def test_schema_doc_is_up_to_date():
    spec = importlib.util.spec_from_file_location("gen_case_schema", ROOT / "docs" / "gen_case_schema.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    committed = (ROOT / "docs" / "case-schema.md").read_text(encoding="utf-8")
    assert gen.render() == committed, "run `python docs/gen_case_schema.py` and commit the result"


def test_every_field_has_a_description():
    from slidesim.case import SCHEMA_MODELS

    for model in SCHEMA_MODELS:
        assert model.model_config.get("extra") == "forbid", model.__name__
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name}"


# ---------------------------------------------------------------------------- cache key
def test_cache_key():
    base = _raw(JIU / "quick.yaml")
    key = case_cache_key(_parse(copy.deepcopy(base)))
    assert len(key) == 64
    assert key == case_cache_key(_parse(copy.deepcopy(base)))

    longer = copy.deepcopy(base)
    longer["run"]["duration_s"] = 999.0
    longer["run"]["output_interval_s"] = 0.5
    longer["triggers"]["water_table"]["final_height_m"] = 30.0
    assert case_cache_key(_parse(longer)) == key

    material = copy.deepcopy(base)
    material["materials"]["L3"] = dict(material["materials"]["L3"], mu_s=0.35)
    assert case_cache_key(_parse(material)) != key

    seed = copy.deepcopy(base)
    seed["run"]["seed"] = 2
    seed["run"]["preparation"]["deposition"]["seed"] = 2
    assert case_cache_key(_parse(seed)) != key

    deposited = case_cache_key(_parse(copy.deepcopy(base)), "deposited")
    solver = copy.deepcopy(base)
    solver["solver"].update(convergence="rms_velocity_change", tolerance=1e-4)
    assert case_cache_key(_parse(solver)) != key
    assert case_cache_key(_parse(solver), "deposited") == deposited
    with pytest.raises(ValueError):
        case_cache_key(_parse(copy.deepcopy(base)), "bogus")


def test_cache_key_follows_the_section_content_not_its_path(tmp_path):
    base = _raw(JIU / "quick.yaml")
    key = case_cache_key(_parse(copy.deepcopy(base)))
    geo = json.loads((JIU / "section.geojson").read_text())
    (tmp_path / "section.geojson").write_text(json.dumps(geo))
    assert case_cache_key(_parse(copy.deepcopy(base), base_dir=tmp_path)) == key
    # Move the head-scarp wall: a different section, a different key.
    for feat in geo["features"]:
        if feat["properties"]["name"] == "HS":
            feat["geometry"]["coordinates"][1] = [21.0, 594.0]
    (tmp_path / "section.geojson").write_text(json.dumps(geo))
    assert case_cache_key(_parse(copy.deepcopy(base), base_dir=tmp_path)) != key


def test_relaxation_time_step_is_checked_and_keys_the_cache():
    data = load_yaml((JIU / "quick.yaml").read_text())
    base = parse_case(copy.deepcopy(data), JIU)
    dt_max, _, _ = max_time_step(base.case)
    data["run"]["preparation"]["relaxation"]["dt_s"] = 2 * dt_max
    with pytest.raises(CaseError) as err:
        parse_case(copy.deepcopy(data), JIU)
    assert "run.preparation.relaxation.dt_s" in str(err.value)
    assert "fix: set run.preparation.relaxation.dt_s" in str(err.value)
    data["run"]["preparation"]["relaxation"]["dt_s"] = 0.5 * dt_max
    faster = parse_case(copy.deepcopy(data), JIU)
    assert case_cache_key(faster, "relaxed") != case_cache_key(base, "relaxed")
    assert case_cache_key(faster, "deposited") == case_cache_key(base, "deposited")
