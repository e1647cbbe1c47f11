"""`slidesim init`: a documented case that `check` accepts, for any reasonable options."""

from __future__ import annotations

import json

import pytest
import yaml
from click.testing import CliRunner

from slidesim.case import load_case
from slidesim.cli import main


def test_default_case_is_valid_and_small(tmp_path):
    result = CliRunner().invoke(main, ["init", "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    loaded = load_case(payload["case"])
    assert loaded.section.domain_names == ["L1", "L2"]
    assert 300 < payload["size_estimate"]["n_disks"] < 1500  # a run of minutes
    text = (tmp_path / "case.yaml").read_text()
    assert text.count("#") > 15  # every section commented
    bound = 0.05 * (0.5 * loaded.case.materials['L1'].grains.d_min_m / 9.81) ** 0.5
    assert loaded.case.solver.dt_s <= 0.26 * bound  # a quarter of the stability bound, 2 digits


def test_options_reach_the_case(tmp_path):
    args = ["init", "--out", str(tmp_path), "--dip-deg", "15", "--length-m", "500", "--layers",
            "5,8,12", "--d-min-m", "1", "--d-max-m", "3", "--mu-s", "0.5", "--sigma-a", "2e5",
            "--water-height-m", "12"]
    assert CliRunner().invoke(main, args).exit_code == 0
    loaded = load_case(tmp_path / "case.yaml")
    assert loaded.section.domain_names == ["L1", "L2", "L3"]
    case = loaded.case
    assert case.materials["L3"].mu_s == 0.5 and case.materials["L1"].sigma_a_n_m == 2e5
    assert case.materials["L2"].grains.d_max_m == 3
    assert case.triggers.water_table.final_height_m == 12
    raw = yaml.safe_load((tmp_path / "case.yaml").read_text())
    assert raw["section"] == {"file": "section.geojson"}


def test_existing_files_need_force(tmp_path):
    assert CliRunner().invoke(main, ["init", "--out", str(tmp_path)]).exit_code == 0
    again = CliRunner().invoke(main, ["init", "--out", str(tmp_path), "--json"])
    assert again.exit_code == 2 and "--force" in json.loads(again.stdout)["error"]
    assert CliRunner().invoke(main, ["init", "--out", str(tmp_path), "--force"]).exit_code == 0


@pytest.mark.parametrize("args, words", [
    (["--layers", "10,4", "--d-min-m", "2", "--d-max-m", "5"], "thinner than the largest grain"),
    (["--d-min-m", "6", "--d-max-m", "5"], "must be smaller than d_max_m"),
    (["--dip-deg", "50"], "Invalid value"),
    (["--layers", "10,abc"], "positive thicknesses"),
    (["--length-m", "20"], "more than half as thick"),
])
def test_bad_options_write_nothing(tmp_path, args, words):
    out = tmp_path / "new"
    result = CliRunner().invoke(main, ["init", "--out", str(out), "--json"] + args)
    assert result.exit_code == 2, result.output
    assert words in json.loads(result.stdout)["error"]
    assert not (out / "case.yaml").exists() and not (out / "section.geojson").exists()
