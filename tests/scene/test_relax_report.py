"""One relaxation report for both criteria: a slope's preparation and a laboratory sample's;
each gives the keys its users read (the preparation cache, summary.json's preparation_report,
the biaxial summary's sample_relaxation), in their order."""

from __future__ import annotations

import pytest

from slidesim.scene.relax.criterion import SAMPLE, SLOPE, RelaxationReport, SlopeRelaxation

SLOPE_KEYS = ["reached", "reason", "time_s", "steps", "wall_time_s", "kinetic_energy_j",
              "peak_kinetic_energy_j", "kinetic_energy_ratio", "ke_per_weight_diameter",
              "max_velocity_m_s", "solid_fraction", "coordination", "max_overlap_m",
              "nonconverged_steps", "mean_sweeps", "n_disks", "criterion"]
SAMPLE_KEYS = ["reached", "damped_time_s", "window_s", "total_time_s", "wall_balance",
               "solid_fraction_drift", "kinetic_energy_ratio", "coordination",
               "coordination_nonrattler", "rattler_fraction", "n_steps", "nonconverged_steps",
               "wall_time_s", "criterion"]


def _slope() -> RelaxationReport:
    return RelaxationReport(
        reached=True, reason="max v < 0.01 m/s", time_s=2.5, steps=250, wall_time_s=1.5,
        kinetic_energy_j=3.0, peak_kinetic_energy_j=3e5, kinetic_energy_ratio=1e-5,
        ke_per_weight_diameter=2e-9, max_velocity_m_s=4e-3, solid_fraction=0.83,
        coordination=3.9, max_overlap_m=1e-3, nonconverged_steps=2, mean_sweeps=17.0,
        n_disks=400, criterion={"max_velocity": 0.01})


def _sample() -> RelaxationReport:
    return RelaxationReport(
        criterion_name=SAMPLE, reached=False, damped_time_s=3.0, window_s=0.5, time_s=8.5,
        wall_balance=0.02, solid_fraction_drift=4e-4, kinetic_energy_ratio=3e-5,
        coordination=3.6, coordination_nonrattler=4.0, rattler_fraction=0.08, steps=1700,
        nonconverged_steps=0, wall_time_s=12.0, criterion={"wall_balance_tol": 0.05})


@pytest.mark.parametrize("make, name, keys", [(_slope, SLOPE, SLOPE_KEYS),
                                              (_sample, SAMPLE, SAMPLE_KEYS)])
def test_each_criterion_keeps_its_keys_and_round_trips(make, name, keys):
    report = make()
    d = report.as_dict()
    assert list(d) == keys
    assert RelaxationReport.from_dict(d, name) == report
    d["criterion"]["changed"] = 1.0  # the dict is a copy
    assert "changed" not in report.criterion


def test_a_sample_reports_its_time_and_steps_under_their_names():
    d = _sample().as_dict()
    assert d["total_time_s"] == 8.5 and d["n_steps"] == 1700
    assert "NOT RELAXED" in _sample().summary() and "wall balance 0.02" in _sample().summary()
    assert _slope().summary().startswith("relaxed: max v < 0.01 m/s")


def test_a_report_missing_its_criterion_fields_is_refused():
    with pytest.raises(ValueError, match="needs damped_time_s"):
        RelaxationReport(criterion_name=SAMPLE, reached=True, time_s=1.0, steps=1,
                         wall_time_s=0.1, kinetic_energy_ratio=0.0, coordination=4.0,
                         nonconverged_steps=0)
    with pytest.raises(ValueError, match="choose from"):
        RelaxationReport(criterion_name="biaxial", reached=True, time_s=1.0, steps=1,
                         wall_time_s=0.1, kinetic_energy_ratio=0.0, coordination=4.0,
                         nonconverged_steps=0)
    with pytest.raises(ValueError, match="unknown keys damped_time_s, window_s, total_time_s"):
        RelaxationReport.from_dict(_sample().as_dict(), SLOPE)


def test_slope_relaxation_reads_back_its_stages():
    stages = SlopeRelaxation(_slope(), _slope(), 10, 1)
    again = SlopeRelaxation.from_dict(stages.as_dict())
    assert again.settle == stages.settle and again.equilibrate == stages.equilibrate
