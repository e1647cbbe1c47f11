import json

import h5py
from click.testing import CliRunner

from slidesim.cli_labtests import biaxial_command, shear_command

BIAXIAL_KEYS = ("phi_peak_deg", "phi_res_deg", "cohesion_peak_pa", "cohesion_res_pa",
                "adhesion_pa", "dilatancy_deg", "inertial_number_max", "wall_time_s")
SHEAR_KEYS = ("mu_c", "solid_fraction", "skeleton_solid_fraction", "partial_friction", "k",
              "anisotropy", "wall_time_s")


def test_biaxial_cli_writes_summary(tmp_path):
    out = tmp_path / "biax"
    res = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--pressures", "1e6,2e6",
        "--n", "60", "--strain-max", "0.02", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    for key in BIAXIAL_KEYS:
        assert key in summary
    assert json.loads(res.stdout.strip().splitlines()[-1])["phi_peak_deg"] == summary["phi_peak_deg"]
    with h5py.File(out / "biaxial.h5") as f:
        assert f["test_0/q"].attrs["units"] == "N/m"
    assert (out / "figures" / "mohr_circles.png").exists()


def test_biaxial_cli_membrane_option(tmp_path):
    out = tmp_path / "column"
    res = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--pressures", "1e6,2e6",
        "--n", "60", "--strain-max", "0.01", "--membrane", "column", "--max-sweeps", "150",
        "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert "column" in json.dumps(summary)
    assert summary["max_sweeps"] == 150
    no_sweeps = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--max-sweeps", "0",
        "--out", str(tmp_path / "y")])
    assert no_sweeps.exit_code == 2 and "--max-sweeps" in no_sweeps.output
    bad = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--membrane", "rubber",
        "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "--membrane" in bad.output


def test_shear_cli_writes_summary(tmp_path):
    out = tmp_path / "shear"
    res = CliRunner().invoke(shear_command, [
        "--mu-s", "0.3", "--mu-r", "0", "--n", "60", "--gamma", "0.3", "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    for key in SHEAR_KEYS:
        assert key in summary
    assert (out / "figures" / "force_network.png").exists()


def test_bad_pressures_exit_2(tmp_path):
    res = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0", "--sigma-a", "0", "--pressures", "abc",
        "--out", str(tmp_path)])
    assert res.exit_code == 2
