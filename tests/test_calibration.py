"""Calibration tables: spec validation, a tiny resumable sweep, the inverse look-up.

The inverse is checked on a synthetic table made from known smooth functions (below), so the
answer is known exactly. Tolerances: the angles are linear in (μ_s, μ_r) and c is linear in σ_a,
so multilinear interpolation reproduces them except for the curvature of tan φ*_P in μ, whose
interpolation error is ≤ h²/8 |∂²c/∂μ_s²| ≈ 0.01/8 × 0.7 A* ≈ 0.15 % of c on the 0.1 grid;
the bounded optimiser and the tie-break penalty (1e-3 in box units against a curvature of
≈ 400 per box unit²) move the solution by ≲ 1e-5 of the box. Hence 0.05° on the angles, 1 % on
c, and 0.005 on μ / 2 % on σ_a when three targets make the answer unique.
"""

import json
import math
import warnings

import pytest
import yaml
from click.testing import CliRunner

from slidesim.calibration import (CalibrationWarning, SpecError, calibrate, empty_table,
                                  load_table, parse_spec, pending_points, point_key, run_sweep)
from slidesim.cli_calibrate import calibrate_command, sweep_command

# --------------------------------------------------------------------------- synthetic table
BETA = 0.8


def phi_peak(mu_s, mu_r):
    return 18.0 + 35.0 * mu_s + 25.0 * mu_r


def phi_res(mu_s, mu_r):
    return 12.0 + 30.0 * mu_s + 5.0 * mu_r


def cohesion(mu_s, mu_r, sigma_a):
    return BETA * sigma_a * math.tan(math.radians(phi_peak(mu_s, mu_r)))


def synthetic_table():
    table = empty_table("synthetic")
    for mu_s in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6):
        for mu_r in (0.0, 0.1, 0.25):
            for sigma_a in (0.0, 5e4, 1e5, 2e5, 4e5):
                table["points"].append({
                    "key": f"{mu_s}-{mu_r}-{sigma_a}", "mu_s": mu_s, "mu_r": mu_r,
                    "sigma_a_pa": sigma_a, "phi_peak_deg": phi_peak(mu_s, mu_r),
                    "phi_res_deg": phi_res(mu_s, mu_r),
                    "cohesion_pa": cohesion(mu_s, mu_r, sigma_a),
                    "adhesion_pa": BETA * sigma_a, "dilatancy_deg": 5.0})
    return table


def test_inverse_recovers_parameters_with_three_targets():
    truth = (0.33, 0.12, 1.3e5)
    res = calibrate(synthetic_table(), phi_peak(*truth[:2]), cohesion(*truth),
                    phi_res(*truth[:2]))
    p = res.parameters
    assert res.matched and not res.warnings
    assert p["mu_s"] == pytest.approx(truth[0], abs=5e-3)
    assert p["mu_r"] == pytest.approx(truth[1], abs=5e-3)
    assert p["sigma_a_pa"] == pytest.approx(truth[2], rel=0.02)
    assert res.predicted["phi_peak_deg"] == pytest.approx(phi_peak(*truth[:2]), abs=0.05)
    assert res.predicted["cohesion_pa"] == pytest.approx(cohesion(*truth), rel=0.01)
    assert len(res.nearest) == 3 and res.nearest[0]["target_misfit"] <= res.nearest[1]["target_misfit"]
    assert res.relation["beta"] == pytest.approx(BETA, rel=1e-6)


def test_inverse_two_targets_lands_on_the_solution_curve():
    # φ*_P and c only: a curve of solutions; the chosen point must satisfy both exactly
    res = calibrate(synthetic_table(), 38.5, 88e3)
    p = res.parameters
    assert res.matched and not res.warnings
    assert phi_peak(p["mu_s"], p["mu_r"]) == pytest.approx(38.5, abs=0.05)
    assert cohesion(p["mu_s"], p["mu_r"], p["sigma_a_pa"]) == pytest.approx(88e3, rel=0.01)


@pytest.mark.parametrize("target, quantity, parameter", [
    ({"phi_peak_deg": 60.0, "cohesion_pa": 50e3}, "phi_peak_deg", "mu_s"),
    ({"phi_peak_deg": 30.0, "cohesion_pa": 1e6}, "cohesion_pa", "sigma_a"),
])
def test_out_of_range_target_warns_and_names_the_parameter(target, quantity, parameter):
    with pytest.warns(CalibrationWarning) as record:
        res = calibrate(synthetic_table(), target["phi_peak_deg"], target["cohesion_pa"])
    text = " ".join(str(w.message) for w in record)
    assert quantity in text and "extrapolation" in text and f"extend {parameter}" in text
    assert not res.matched
    if quantity == "cohesion_pa":  # the SPEC §5 relation gives the σ_a to try
        expected = 1e6 / (BETA * math.tan(math.radians(30.0)))
        assert res.relation["sigma_a_pa"] == pytest.approx(expected, rel=1e-6)


def test_calibrate_cli_json(tmp_path):
    path = tmp_path / "table.json"
    path.write_text(json.dumps(synthetic_table()))
    out = CliRunner().invoke(calibrate_command, ["--phi-peak", "38.5", "--cohesion", "88e3",
                                                 "--table", str(path), "--json"])
    assert out.exit_code == 0, out.output
    d = json.loads(out.stdout)
    assert d["matched"] and set(d["parameters"]) == {"mu_s", "mu_r", "sigma_a_pa"}
    text = CliRunner().invoke(calibrate_command, ["--phi-peak", "60", "--cohesion", "88e3",
                                                  "--table", str(path)])
    assert text.exit_code == 0 and "extrapolation" in text.output


def test_only_one_protocol_is_used():
    table = synthetic_table()
    extra = [{**r, "key": r["key"] + "-b", "protocol": {"n_disks": 50}, "phi_peak_deg": 0.0}
             for r in table["points"][:5]]
    table["points"] += extra
    with pytest.warns(CalibrationWarning, match="2 protocols"):
        res = calibrate(table, 38.5, 88e3)
    assert res.protocol["n_points"] == 105 and res.matched


def test_incomplete_grid_is_refused():
    table = synthetic_table()
    table["points"] = table["points"][1:]
    with pytest.raises(SpecError, match="not a full"):
        calibrate(table, 35.0, 50e3)


# ------------------------------------------------------------------------------ validation
GOOD = {"mu_s": [0.3, 0.1], "mu_r": [0.0], "sigma_a_pa": [0.0, 1e5],
        "pressures_pa": [1e5, 2e5], "protocol": {"n_disks": 100, "seeds": [1]}}


@pytest.mark.parametrize("change, field", [
    ({"mu_z": [0.1]}, "mu_z"),
    ({"protocol": {"n_disk": 100}}, "protocol.n_disk"),
    ({"protocol": {"n_disks": 5}}, "protocol.n_disks"),
    ({"protocol": {"seeds": [1, 1]}}, "protocol.seeds"),
    ({"protocol": {"membrane": "walls"}}, "protocol.membrane"),
    ({"pressures_pa": [1e5]}, "pressures_pa"),
    ({"pressures_pa": [1e5, -2e5]}, "pressures_pa"),
    ({"mu_s": [0.1, 0.1]}, "mu_s"),
    ({"sigma_a_pa": [-1.0]}, "sigma_a_pa"),
    ({"mu_r": "0.1"}, "mu_r"),
    ({"mu_s": [0.1, float("inf")]}, "mu_s.1"),
    ({"pressures_pa": [1e5, float("nan")]}, "pressures_pa.1"),
    ({"protocol": {"n_disks": True}}, "protocol.n_disks"),
    ({"protocol": {"tolerance": float("inf")}}, "protocol.tolerance"),
])
def test_spec_errors_name_the_field(change, field):
    with pytest.raises(SpecError) as err:
        parse_spec({**GOOD, **change}, "spec.yaml")
    assert f"spec.yaml: {field}:" in str(err.value)


def test_spec_points_and_keys():
    spec = parse_spec(GOOD)
    assert spec.mu_s == [0.1, 0.3] and len(spec.points()) == 4
    keys = {point_key(p, spec.pressures_pa, spec.protocol) for p in spec.points()}
    assert len(keys) == 4
    other = parse_spec({**GOOD, "protocol": {"n_disks": 100, "seeds": [2]}})
    assert point_key(spec.points()[0], spec.pressures_pa, spec.protocol) != point_key(
        other.points()[0], other.pressures_pa, other.protocol)
    # the membrane is part of the protocol: a column-membrane point is not an envelope one
    column = parse_spec({**GOOD, "protocol": {**GOOD.get("protocol", {}), "membrane": "column"}})
    assert spec.protocol.membrane == "envelope" and column.protocol.settings().membrane == "column"
    assert point_key(spec.points()[0], spec.pressures_pa, spec.protocol) != point_key(
        column.points()[0], column.pressures_pa, column.protocol)


def test_sweep_cli_bad_spec_exits_2(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text("mu_s: [0.1]\nmu_r: [0]\nsigma_a_pa: [0]\npressures_pa: [1e5, 2e5]\n"
                    "protocol: {n_disk: 100}\n")
    out = CliRunner().invoke(sweep_command, [str(spec), "--out", str(tmp_path / "t.json")])
    assert out.exit_code == 2 and "protocol.n_disk" in out.output
    missing = CliRunner().invoke(sweep_command, [str(tmp_path / "none.yaml"), "--out",
                                                 str(tmp_path / "t.json")])
    assert missing.exit_code == 2 and "none.yaml" in missing.output


# ------------------------------------------------------------------------------ tiny sweeps
TINY = {"mu_s": [0.1, 0.5], "mu_r": [0.0], "sigma_a_pa": [0.0], "pressures_pa": [1e6, 2e6],
        "protocol": {"n_disks": 100, "seeds": [3], "strain_max": 0.04, "tolerance": 1e-2}}


def _values(table):
    return {r["key"]: (r["phi_peak_deg"], r["cohesion_pa"], r["phi_res_deg"])
            for r in table["points"]}


@pytest.fixture(scope="module")
def tiny_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "table.json"
    spec = parse_spec(TINY)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        report = run_sweep(spec, out, scheduler="synchronous")
    return spec, out, report


def test_tiny_sweep_writes_a_table_and_resumes(tiny_table):
    spec, out, report = tiny_table
    assert (report.computed, report.skipped, report.failed) == (2, 0, 0)
    table = load_table(out)
    assert len(table["points"]) == 2
    for r in table["points"]:
        assert 0 < r["phi_peak_deg"] < 60 and r["wall_time_s"] > 0 and "errors" in r
    assert not list(out.parent.glob(".*.tmp"))  # the atomic write left no temporary file
    again = run_sweep(spec, out, scheduler="synchronous")
    assert (again.computed, again.skipped) == (0, 2)
    assert load_table(out) == table
    # the command line: same spec as YAML, nothing left to compute
    spec_file = out.parent / "tiny.yaml"
    spec_file.write_text(yaml.safe_dump(TINY))
    cli = CliRunner().invoke(sweep_command, [str(spec_file), "--out", str(out), "--scheduler",
                                             "synchronous", "--json"])
    assert cli.exit_code == 0, cli.output
    assert json.loads(cli.output.splitlines()[-1])["skipped"] == 2
    # a grown spec computes only the new point
    bigger = parse_spec({**TINY, "mu_s": [0.1, 0.3, 0.5]})
    assert [p["mu_s"] for p in pending_points(bigger, table)] == [0.3]


def test_tiny_sweep_on_a_local_cluster_is_deterministic(tiny_table, tmp_path):
    """The LocalCluster path (2 worker processes) gives the same values as the in-process run."""
    spec, reference, _ = tiny_table
    out = tmp_path / "cluster.json"
    report = run_sweep(spec, out, n_workers=2)
    assert report.computed == 2 and report.failed == 0 and "LocalCluster" in report.scheduler
    assert _values(load_table(out)) == _values(load_table(reference))


def test_a_sweep_keeps_each_series_and_grows_seeds_without_redoing_them(tiny_table, tmp_path):
    """Every finished series is stored; a point whose seeds grow from [3] to [3, 5] computes
    seed 5 only, and keeps seed 3's values to the last digit."""
    spec, reference, report = tiny_table
    first = load_table(reference)
    assert report.series == 2 and len(first["series"]) == 2
    assert {e["seed"] for e in first["series"]} == {3}
    assert all(e["cpu_time_s"] > 0 and e["point_key"] in {r["key"] for r in first["points"]}
               for e in first["series"])
    out = tmp_path / "grown.json"
    out.write_text(reference.read_text())
    grown = parse_spec({**TINY, "protocol": {**TINY["protocol"], "seeds": [3, 5]}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        again = run_sweep(grown, out, scheduler="synchronous")
    assert (again.computed, again.series, again.failed) == (2, 2, 0)
    table = load_table(out)
    assert sorted(e["seed"] for e in table["series"]) == [3, 3, 5, 5]
    by_params = {(r["mu_s"], tuple(r["protocol"]["seeds"])): r for r in table["points"]}
    for mu_s in (0.1, 0.5):
        old, new = by_params[(mu_s, (3,))], by_params[(mu_s, (3, 5))]
        assert new["per_seed"]["phi_peak_deg"][0] == old["phi_peak_deg"]
        assert new["error_kind"].startswith("95 % half-width over 2 seeds")
    # the same spec once more: nothing to compute, not even a series
    third = run_sweep(grown, out, scheduler="synchronous")
    assert (third.computed, third.series, third.skipped) == (0, 0, 2)
