"""Named biaxial protocols: the default is the certified one, names and flags change the
settings, the stated errors are the measured ones and are printed (no long simulation here)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from slidesim.calibration import Protocol, parse_spec, point_key
from slidesim.cli_labtests import biaxial_command, resolve_protocol
from slidesim.errors import InputError
from slidesim.labtests.protocols import (CERTIFIED, LOW_PRESSURES_PA, PROTOCOLS, BiaxialProtocol,
                                         ErrorTerm, get_protocol, matching_protocol)

ROOT = Path(__file__).resolve().parents[2]
ANALYSIS = ROOT / "calibration" / "results" / "analysis.json"
GRID = {"mu_s": [0.3], "mu_r": [0.1], "sigma_a_pa": [1e5]}


def test_the_default_is_the_certified_peak_protocol():
    protocol = resolve_protocol(None)
    assert protocol is PROTOCOLS[CERTIFIED] and CERTIFIED == "peak"
    assert (protocol.n_disks, protocol.tolerance, protocol.max_sweeps, protocol.strain_max,
            protocol.inertial_target, protocol.membrane) == (1600, 1e-5, 20000, 0.005, 4e-3,
                                                             "envelope")
    assert protocol.pressures_pa == LOW_PRESSURES_PA == (1e5, 2e5, 4e5, 8e5, 1.6e6)
    settings = protocol.settings()
    assert (settings.tolerance, settings.max_sweeps, settings.strain_max) == (1e-5, 20000, 0.005)
    text = "\n".join(protocol.error_lines())
    for part in ("solver", "± 0.14°", "sample size", "c −7.6 %", "seed scatter", "c ± 4.5 %",
                 "φ*_R and ψ: not given"):
        assert part in text


def test_a_named_option_changes_the_settings():
    fast, full = resolve_protocol("peak-fast"), resolve_protocol("full")
    assert fast.max_sweeps == 1000 and fast.strain_max == 0.005 and not fast.modified
    assert full.strain_max == 0.10 and "phi_res_deg" in full.measures
    assert "phi_res_deg" not in PROTOCOLS["peak"].measures
    assert "c −10.1 %" in "\n".join(fast.error_lines())
    reduced = resolve_protocol("reduced")
    assert (reduced.n_disks, reduced.tolerance, reduced.max_sweeps) == (400, 1e-3, 200)
    with pytest.raises(InputError, match="peak-fast"):
        get_protocol("nosuch")


def test_a_flag_overrides_one_setting_and_drops_the_stated_error():
    protocol = resolve_protocol("peak", n_disks=400, pressures="1e6,2e6")
    assert protocol.n_disks == 400 and protocol.pressures_pa == (1e6, 2e6)
    assert protocol.tolerance == 1e-5 and protocol.max_sweeps == 20000
    assert protocol.modified == ("n_disks", "pressures_pa") and protocol.errors == ()
    assert protocol.label() == "peak, modified: n_disks, pressures_pa"
    assert protocol.error_lines()[0].startswith("no stated error: n_disks, pressures_pa")
    assert protocol.as_dict()["stated_error"] is None
    same = resolve_protocol("peak", n_disks=1600, tolerance=1e-5)
    assert same is PROTOCOLS["peak"]  # a flag given with the protocol's own value is no change
    with pytest.raises(InputError, match="unknown setting"):
        PROTOCOLS["peak"].replace(seeds=[1])


def test_the_mean_of_several_series_states_its_scatter():
    lines = PROTOCOLS["peak"].error_lines(4)
    assert any("mean of 4" in line and "φ*_P ± 0.245°" in line for line in lines)


def _std_pct(stats):
    return 100 * stats["std"] / stats["mean"]


def test_the_stated_errors_are_the_measured_ones():
    """Each number of the peak protocols' stated error, recomputed from the study's results."""
    study = json.loads(ANALYSIS.read_text())
    rows = {r["protocol"]: r for r in study["peak_protocol"]["protocols"]
            if r["factor"] != "definition"}
    n3200 = rows["n3200 tol1e-05 sweeps20000"]
    big_phi = sum(n3200["phi_peak_deg"]["values"]) / 2
    big_c = sum(n3200["cohesion_peak_pa"]["values"]) / 2
    reference = study["peak_protocol"]["reference"]["cohesion_peak_pa"]["values"]
    for name, row in (("peak", "n1600 tol1e-05 sweeps20000"),
                      ("peak-fast", "n1600 tol1e-05 sweeps1000")):
        terms = {t.source: t for t in PROTOCOLS[name].errors}
        measured, everyone = rows[row], rows[row]["all_seeds"]
        solver_c = max(abs(e) / c for e, c in zip(measured["cohesion_peak_pa"]["error"]["values"],
                                                 reference))
        assert terms["solver"].cohesion_pct == pytest.approx(100 * solver_c, abs=0.05)
        assert terms["solver"].phi_peak_deg == pytest.approx(
            measured["phi_peak_deg"]["error"]["max"], abs=0.006)
        assert terms["sample size"].cohesion_pct == pytest.approx(
            100 * (everyone["cohesion_peak_pa"]["mean"] / big_c - 1), abs=0.05)
        assert terms["sample size"].phi_peak_deg == pytest.approx(
            everyone["phi_peak_deg"]["mean"] - big_phi, abs=0.006)
        assert terms["seed scatter"].cohesion_pct == pytest.approx(
            _std_pct(everyone["cohesion_peak_pa"]), abs=0.05)
        assert terms["seed scatter"].phi_peak_deg == pytest.approx(
            everyone["phi_peak_deg"]["std"], abs=0.006)
        assert PROTOCOLS[name].cpu_s == pytest.approx(measured["cpu_s"]["mean"], abs=0.5)
    full = study["reproduction"]["table51_converged"]["row"]
    scatter = {t.source: t for t in PROTOCOLS["full"].errors}["seed scatter"]
    assert scatter.cohesion_pct == pytest.approx(_std_pct(full["cohesion_peak_pa"]["converged"]),
                                                 abs=0.05)
    assert scatter.phi_res_deg == pytest.approx(full["phi_res_deg"]["converged"]["std"], abs=0.006)
    assert PROTOCOLS["full"].cpu_s == pytest.approx(full["cpu_s"]["mean"], abs=0.5)


def test_every_protocol_states_its_error_and_cost():
    for protocol in PROTOCOLS.values():
        sources = {t.source for t in protocol.errors}
        assert "seed scatter" in sources and protocol.cpu_s > 0
        for term in protocol.errors:
            assert term.where and term.how


def test_sweep_specs_name_a_protocol():
    spec = parse_spec({**GRID, "protocol": {"name": "peak", "seeds": [1, 2, 3, 4]}})
    assert spec.pressures_pa == list(LOW_PRESSURES_PA)
    assert spec.protocol.max_sweeps == 20000 and spec.protocol.seeds == [1, 2, 3, 4]
    assert spec.protocol.protocol_name(spec.pressures_pa) == "peak"
    plain = parse_spec({**GRID, "protocol": "peak-fast"})
    assert plain.protocol.protocol_name(plain.pressures_pa) == "peak-fast"
    changed = parse_spec({**GRID, "protocol": {"name": "peak", "tolerance": 1e-4}})
    assert changed.protocol.tolerance == 1e-4
    assert changed.protocol.protocol_name(changed.pressures_pa) is None
    # the defaults are the reduced protocol: naming it changes no key of an existing table
    default = parse_spec({**GRID, "pressures_pa": list(LOW_PRESSURES_PA)})
    named = parse_spec({**GRID, "protocol": "reduced"})
    assert default.protocol == named.protocol == Protocol()
    point = default.points()[0]
    assert point_key(point, default.pressures_pa, default.protocol) == point_key(
        point, named.pressures_pa, named.protocol)
    assert matching_protocol({**Protocol().model_dump(), "pressures_pa": [1e6, 2e6]}) is None


def test_the_cli_prints_the_stated_error(tmp_path, monkeypatch):
    """A tiny named protocol through the whole command: its settings run, its error prints."""
    tiny = BiaxialProtocol(
        name="tiny", description="test only", n_disks=60, pressures_pa=(1e6, 2e6),
        tolerance=1e-2, max_sweeps=50, strain_max=0.01, cpu_s=1.0,
        errors=(ErrorTerm("seed scatter", "made up for the test", "nowhere", 9.5, 12.0),))
    monkeypatch.setitem(PROTOCOLS, "tiny", tiny)
    out = tmp_path / "tiny"
    res = CliRunner().invoke(biaxial_command, ["--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a",
                                               "1e5", "--protocol", "tiny", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "protocol tiny: n = 60, p = 1–2 MN/m" in res.output
    assert "seed scatter (made up for the test): φ*_P ± 9.5°, c ± 12 % [nowhere]" in res.output
    assert "φ*_R and ψ: not given" in res.output and "s of CPU" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["protocol"]["name"] == "tiny" and summary["max_sweeps"] == 50
    assert summary["protocol"]["stated_error"][0]["cohesion_pct"] == 12.0
    assert len(summary["tests"]) == 2
    flagged = CliRunner().invoke(biaxial_command, [
        "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--protocol", "tiny",
        "--tolerance", "5e-3", "--out", str(tmp_path / "flagged")])
    assert flagged.exit_code == 0, flagged.output
    assert "no stated error: tolerance changed from protocol 'tiny'" in flagged.output
    bad = CliRunner().invoke(biaxial_command, ["--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a",
                                               "1e5", "--protocol", "nosuch", "--out",
                                               str(tmp_path / "x")])
    assert bad.exit_code == 2 and "nosuch" in bad.output and not (tmp_path / "x").exists()


def test_late_peaks_are_named_for_the_peak_protocols_only():
    tests = [{"pressure_pa": 1e5, "eps_q_peak": 4e-4}, {"pressure_pa": 8e5, "eps_q_peak": 4.7e-3}]
    assert PROTOCOLS["peak"].late_peaks(tests) == [(8e5, 4.7e-3)]
    assert PROTOCOLS["full"].late_peaks(tests) == []
