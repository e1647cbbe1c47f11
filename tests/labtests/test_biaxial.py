import math
from dataclasses import replace

import numpy as np
import pytest

from slidesim.labtests.biaxial import BiaxialSettings, run_series
from slidesim.labtests.sample import make_sample


@pytest.fixture(scope="module")
def tiny_series():
    sample = make_sample(100, seed=4)
    settings = BiaxialSettings(strain_max=0.03, confine_time=0.3, ramp_time=0.3, max_sweeps=100)
    return run_series(sample, [1e6, 2e6], 0.3, 0.1, 1e5, settings)


def test_tiny_biaxial_has_positive_deviator_and_a_peak(tiny_series):
    for r in tiny_series.tests:
        assert r.q_peak > 0
        assert r.q_peak >= r.q_residual
        assert 0 < r.eps_q_peak < r.eps_q[-1] + 1e-12
        assert r.inertial_number < 1e-2
        assert r.n_bonds > 0
        assert np.all(np.isfinite(r.eps_p))


def test_tiny_biaxial_envelope_is_finite(tiny_series):
    s = tiny_series.summary()
    assert 0 < s["phi_peak_deg"] < 90
    assert math.isfinite(s["cohesion_peak_pa"])
    for key in ("phi_peak_deg", "phi_res_deg", "cohesion_peak_pa", "cohesion_res_pa",
                "adhesion_pa", "dilatancy_deg", "inertial_number_max"):
        assert key in s


def test_velocity_measure_tolerance_is_a_fraction_of_the_wall_speed():
    """With measure max_velocity_change the solver's tolerance (m/s) is the protocol's
    tolerance times the top wall's speed at that pressure; v ∝ √p below the travel cap, so
    four times the pressure doubles it. The other settings pass through unchanged."""
    from slidesim.labtests.biaxial import build, wall_speed

    sample = make_sample(60, seed=3)
    settings = BiaxialSettings(measure="max_velocity_change", tolerance=1e-3, relaxation=1.2,
                               dt_reference_pressure=None, dt=1e-3)
    low, high = (build(sample, p, 0.3, 0.1, 0.0, settings)[0].solver for p in (1e5, 4e5))
    assert low.measure == "max_velocity_change" and low.relaxation == 1.2
    assert math.isclose(low.tolerance, 1e-3 * wall_speed(settings, 1e5), rel_tol=1e-12)
    assert math.isclose(high.tolerance / low.tolerance, 2.0, rel_tol=1e-12)
    plain = build(sample, 1e5, 0.3, 0.1, 0.0, replace(settings, measure="mean_impulse_change"))
    assert plain[0].solver.tolerance == 1e-3


def test_peak_search_ignores_the_half_window_at_the_curve_end():
    # a curve still rising when the test stops, whose last point is a spike of the wall force:
    # the centred mean over the last points has fewer samples, so the spike must not become
    # the peak; an interior maximum is found where it is
    from slidesim.labtests.biaxial import find_peak

    eps_q = np.linspace(0.0, 0.01, 60)
    rising = 1e5 * eps_q / 0.01
    rising[-1] += 5e4
    ipk, q_peak = find_peak(rising, eps_q, smooth_points=9)
    assert ipk == len(eps_q) - 5
    # a full nine-point window centred there: the line's value plus a ninth of the spike
    assert q_peak == pytest.approx(1e5 * eps_q[-5] / 0.01 + 5e4 / 9, rel=1e-12)
    hump = 1e5 * np.exp(-(((eps_q - 0.004) / 0.001) ** 2))
    ipk, q_peak = find_peak(hump, eps_q, smooth_points=9)
    assert eps_q[ipk] == pytest.approx(0.004, abs=0.01 / 59)
    assert q_peak < 1e5  # the running mean flattens the hump


def test_a_test_stopped_early_is_the_full_test_up_to_there():
    # the peak-only protocol (calibration/reproduction_study.py PEAK_ONLY) stops at ε1 = 0.005:
    # runs are deterministic, so its curve is the first part of the full test's, point for
    # point, and its q_peak is the full test's wherever the full peak is in that part
    from slidesim.labtests.biaxial import run_biaxial

    sample = make_sample(100, seed=4)
    # a converged solver (tolerance 1e-5): the cemented peak comes first (docs/labtests.md)
    full = BiaxialSettings(strain_max=0.02, confine_time=0.3, ramp_time=0.3, tolerance=1e-5,
                           max_sweeps=3000, sample_every=2)
    short = replace(full, strain_max=0.005)
    a = run_biaxial(sample, 1e5, 0.3, 0.1, 4e5, full)
    b = run_biaxial(sample, 1e5, 0.3, 0.1, 4e5, short)
    k = len(b.q)
    assert 10 < k < len(a.q)
    np.testing.assert_array_equal(b.q, a.q[:k])
    np.testing.assert_array_equal(b.eps_q, a.eps_q[:k])
    # a strong cement at low pressure: the full test's peak is the early, cemented one
    assert a.eps_1[np.argmin(np.abs(a.eps_q - a.eps_q_peak))] < 0.004
    assert b.q_peak == a.q_peak
