"""The biaxial membranes (docs/labtests.md, "Membranes"): the envelope membrane's forces are the
gradient of p × the enclosed area, a frictionless sample (μ_s = 0, σ_a = 0) no longer runs
away, and run_series records its Δt/2 retries."""

import logging
import math

import numpy as np
import pytest

from slidesim.errors import SolverDivergedError
from slidesim.labtests import biaxial
from slidesim.labtests.biaxial import (BiaxialSettings, _envelope_forces, _first_hits,
                                       run_biaxial, run_series)
from slidesim.labtests.sample import make_sample


def _area_term(x, r, y0, spacing, who, probe, k_cells=20000):
    """Σ over height cells of ∫_cell hit_owner(y) dy (probe-centre position, left side),
    with the owners held fixed, by fine midpoint quadrature."""
    total = 0.0
    for k, i in enumerate(who):
        if i < 0:
            continue
        ys = y0 + (k + (np.arange(k_cells) + 0.5) / k_cells) * spacing
        w = np.sqrt(np.maximum((r[i] + probe) ** 2 - (ys - x[i, 1]) ** 2, 0.0))
        total += np.sum(x[i, 0] - w) * spacing / k_cells
    return total


def test_envelope_force_is_the_gradient_of_the_enclosed_area():
    rng = np.random.default_rng(3)
    # a loose column of disks: several are exposed on the left, partly shadowing each other
    y = np.linspace(1.0, 9.0, 9)
    x = np.column_stack([rng.uniform(0.0, 1.5, 9), y])
    r = rng.uniform(0.4, 0.9, 9)
    y0, y1, spacing, probe = 0.0, 10.0, 0.05, 0.3
    touching = np.ones(9, bool)
    _, who = _first_hits(x, r, y0, y1, spacing, 1.0, touching, probe)
    unit = np.zeros((9, 2))
    _envelope_forces(x, r, y0, spacing, who, probe, 1.0, unit)
    # each loaded cell carries its height, inwards (+x on the left): p per unit height
    assert unit[:, 0].sum() == pytest.approx(spacing * np.sum(who >= 0))
    loaded = np.unique(who[who >= 0])
    assert len(loaded) >= 3
    h = 1e-6
    for i in loaded:
        for axis in (0, 1):
            xp, xm = x.copy(), x.copy()
            xp[i, axis] += h
            xm[i, axis] -= h
            grad = (_area_term(xp, r, y0, spacing, who, probe)
                    - _area_term(xm, r, y0, spacing, who, probe)) / (2 * h)
            assert unit[i, axis] == pytest.approx(grad, rel=2e-3, abs=2e-3 * spacing)


def test_envelope_skips_disks_not_in_contact():
    x = np.array([[0.0, 5.0], [3.0, 5.0]])
    r = np.array([1.0, 1.0])
    _, who = _first_hits(x, r, 0.0, 10.0, 0.1, 1.0, np.array([False, True]), 0.0)
    assert set(who[who >= 0]) == {1}  # the ray passes through the disk in flight


@pytest.fixture(scope="module")
def frictionless():
    # the case of docs/labtests.md that diverged at every Δt with the column membrane
    sample = make_sample(400, seed=1)
    return sample, run_biaxial(sample, 1e6, 0.0, 0.0, 0.0)


def test_frictionless_biaxial_runs_without_runaway(frictionless):
    sample, r = frictionless
    x0, x1, _, _ = sample.box
    width = x1 - x0
    assert r.membrane == "envelope"
    assert r.eps_1[-1] >= BiaxialSettings().strain_max
    # no disk has left: every disk stays within half a sample width of the box
    assert np.all(r.positions[:, 0] > x0 - 0.5 * width)
    assert np.all(r.positions[:, 0] < x1 + 0.5 * width)
    assert np.all(np.isfinite(r.q))


def test_frictionless_strength_is_that_of_a_frictionless_packing(frictionless):
    """A frictionless disk packing resists shear only by its geometry: sin φ* ≈ 0.1 (thesis
    φ*₀ ≈ 7°, sin = 0.12; our frictionless simple shear μ*_c = 0.14 ± 0.04). Its q/p
    oscillates between ≈ 0.1 and 0.6 along the test (rigid frictionless grains rearrange in
    bursts), so the mobilised friction is taken from the mean q over ε_q ≥ 0.05 (sin φ =
    q/(q + 2p)): it must lie in 0.05 < sin φ < 0.2 (2.9°–11.5°; seeds 1–3 give 9.0°, 6.1°,
    4.7°). The peak, the largest smoothed q over the whole curve, must stay below
    sin φ_P = 1/3 (q/p < 1; at μ_s = 0.3, μ_r = 0 the same sample gives q/p = 1.2) and
    above that mean."""
    _, r = frictionless
    p = r.pressure
    q_mean = float(np.mean(r.q[r.eps_q >= 0.05]))
    sin_mob = q_mean / (q_mean + 2 * p)
    sin_peak = r.q_peak / (r.q_peak + 2 * p)
    assert 0.05 < sin_mob < 0.2, math.degrees(math.asin(sin_mob))
    assert sin_mob < sin_peak < 1 / 3, math.degrees(math.asin(sin_peak))


def test_run_series_records_the_dt_half_retry(monkeypatch, caplog):
    sample = make_sample(100, seed=4)
    settings = BiaxialSettings(strain_max=0.01, confine_time=0.2, ramp_time=0.2,
                               max_sweeps=50)
    calls = []
    real = biaxial.run_biaxial

    def flaky(sample, p, *args, **kw):
        calls.append(p)
        if len(calls) == 1:  # the first test diverges once
            raise SolverDivergedError("test: a disk moves too far")
        return real(sample, p, *args, **kw)

    monkeypatch.setattr(biaxial, "run_biaxial", flaky)
    with caplog.at_level(logging.WARNING, logger="slidesim"):
        series = run_series(sample, [1e6, 2e6], 0.3, 0.1, 0.0, settings)
    assert "retrying with dt/2" in caplog.text
    first, second = series.tests
    assert first.retries == 1 and second.retries == 0
    assert first.dt == pytest.approx(0.5 * second.dt * math.sqrt(2.0))  # Δt/2, then √(p_ref/p)
    s = series.summary()
    assert s["retries"] == 1
    assert s["retried_pressures_pa"] == [1e6]
    assert [t["retries"] for t in s["tests"]] == [1, 0]
