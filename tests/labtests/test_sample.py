import numpy as np

from slidesim.labtests.sample import deposit_lowest, make_sample
from slidesim.scene.sizes import UniformByVolume


def test_deposition_has_no_overlap_and_stays_in_the_box():
    rng = np.random.default_rng(1)
    d = UniformByVolume(1.0, 4.0).sample(150, rng)
    x = deposit_lowest(d, 15.0)
    r = d / 2
    assert np.all(x[:, 0] - r >= -1e-9) and np.all(x[:, 0] + r <= 15.0 + 1e-9)
    assert np.all(x[:, 1] - r >= -1e-9)
    gap = np.linalg.norm(x[:, None] - x[None], axis=2) - (r[:, None] + r[None])
    np.fill_diagonal(gap, 1.0)
    assert gap.min() > -1e-6
    solid = np.sum(np.pi * r**2) / (15.0 * np.max(x[:, 1] + r))
    assert solid > 0.7


def test_relaxed_sample_is_static_and_dense():
    s = make_sample(150, seed=3)
    rep = s.report
    assert rep.reached, rep  # the static criterion, not the time cap, ended the relaxation
    assert rep.time_s < 8.0
    assert rep.wall_balance < rep.criterion["wall_balance_tol"]
    assert 0.82 < s.solid_fraction < 0.87  # thesis ν ≈ 0.84
    # frictionless disks: the non-rattlers are (nearly) isostatic, Z → 4
    assert 3.8 < rep.coordination_nonrattler < 4.3
    assert s.coordination > 3.4


def test_periodic_sample_is_static():
    s = make_sample(150, aspect=1.0, d_min=0.6, d_max=2.4, seed=2, periodic=True)
    assert s.report.reached
    assert 0.82 < s.solid_fraction < 0.88
