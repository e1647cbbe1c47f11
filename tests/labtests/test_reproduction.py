"""A small version of the reproduction study (docs/labtests.md), < 90 s.

Bounds with a physical reason, wide enough for a 150-disk sample:
- residual friction rises with the contact friction (3.10: φ*_R ≈ 7° for μ_s → 0, ≈ 15° at μ_s = 0.1, ≈ 24° at
  μ_s = 0.5, thesis fig. 3.9): φ*_R(μ_s = 0.5) > φ*_R(μ_s = 0.1) + 5° (thesis: ≈ 15° against ≈ 24°);
- the adhesion raises the peak strength at a pressure comparable to it (A* ≈ 1.4 σ_a, 3.15):
  q_peak(σ_a = 4p) > q_peak(σ_a = 0) + p at p = 100 kN/m.
"""

import warnings

import numpy as np
import pytest

from slidesim.labtests.biaxial import run_biaxial, run_series
from slidesim.labtests.sample import make_sample


@pytest.fixture(scope="module")
def small_sample():
    return make_sample(150, seed=7)


def test_residual_friction_rises_with_contact_friction(small_sample):
    """Over two 150-disk samples (seeds 7, 8) and two pressures. One test's residual angle moves
    by up to 3° with a change in the solver's last bits (measured: 16.3 → 13.6° at μ_s 0.5,
    seed 7, when the sweep's arithmetic changed), so one sample's difference (7.0 then 4.6°)
    straddles the 5° bound; the difference of the means over both samples is 6.9° (8.4° before)."""
    samples = [small_sample, make_sample(150, seed=8)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        low = [run_series(s, [1e6, 2e6], 0.1, 0.0, 0.0) for s in samples]
        high = [run_series(s, [1e6, 2e6], 0.5, 0.0, 0.0) for s in samples]
    # cohesionless (σ_a = 0): the mobilised angle of each test, sin φ = q / (q + 2p), averaged
    # over the pressures and samples, is less sensitive to a 150-disk sample's scatter than the
    # intercept and slope of a two-circle envelope
    def residual_angle(series):
        return np.mean([np.degrees(np.arcsin(t.q_residual / (t.q_residual + 2 * t.pressure)))
                        for one in series for t in one.tests])

    assert residual_angle(high) > residual_angle(low) + 5.0
    assert residual_angle(low) > 0.0


def test_adhesion_raises_peak_strength(small_sample):
    p = 1e5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        bare = run_biaxial(small_sample, p, 0.3, 0.1, 0.0)
        bonded = run_biaxial(small_sample, p, 0.3, 0.1, 4 * p)
    assert bonded.n_bonds > 0
    assert bonded.q_peak > bare.q_peak + p
