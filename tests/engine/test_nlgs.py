"""The local problems' kernels of slidesim.engine.nlgs on hand-made contacts: effective masses,
targets and activity (prepare_local_problems, 2.33, 2.35, 2.39, 2.40, 2.61, 2.65, 2.70) and the
warm start. The sweep itself: tests/engine/test_contact_rows.py."""

import numpy as np
import pytest

from slidesim.engine import nlgs
from slidesim.state import DISK_DISK, DISK_LINE

DT, THETA = 1e-3, 0.5
INV_MASS = np.array([0.1, 0.05])  # 1/kg
INV_INERTIA = np.array([0.2, 0.125])  # 1/(kg m²)
RADIUS = np.array([1.0, 1.5])  # m
LINE_INV_MASS = np.array([[0.01, 0.0]])  # 1/kg: the line moves along x only


def _problems():
    """Two contacts: disks 0–1 (n = (1, 0)) and disk 0 on segment 0 of line body 0
    (n = (0.6, 0.8))."""
    c = 2
    p = nlgs.LocalProblems(
        i=np.zeros(c, np.int32), j=np.array([1, 0], np.int32),
        kind=np.array([DISK_DISK, DISK_LINE], np.int8),
        normal=np.array([[1.0, 0.0], [0.6, 0.8]]), impulse=np.ones((c, 3)),
        mu_s=np.full(c, 0.5), mu_r=np.zeros(c), roll_length=np.ones(c), tensile=np.zeros(c),
        u_min=np.full(c, np.nan), ut_target=np.full(c, np.nan), w_target=np.full(c, np.nan),
        active=np.zeros(c, np.bool_), inv_mn=np.full(c, np.nan), inv_mt=np.full(c, np.nan),
        inv_mr=np.full(c, np.nan))
    b = nlgs.Bodies(v=np.array([[1.0, 2.0], [-1.0, 0.5]]), omega=np.array([0.3, -0.2]),
                    inv_mass=INV_MASS.copy(), inv_inertia=INV_INERTIA.copy(), r=RADIUS.copy(),
                    line_v=np.array([[0.5, 0.0]]), line_inv_mass=LINE_INV_MASS.copy(),
                    seg_body=np.zeros(1, np.int32))
    return p, b


def _start(b, gap, bonded=(False, False), restitution=0.0):
    """The start of the step: v⁻ = the free velocities of ``b`` (unless changed after)."""
    rest = np.broadcast_to(np.asarray(restitution, float), (2, 3)).copy()
    return nlgs.StepStart(b.v.copy(), b.omega.copy(), b.line_v.copy(), np.asarray(gap, float),
                          np.asarray(bonded, np.bool_), rest)


def test_effective_masses_of_a_disk_pair_and_of_a_disk_on_a_moving_line():
    """1/m_n, 1/m_t, 1/m_r (2.33, 2.35, 2.61): both disks for a pair; the disk and the line's
    free axes, projected on n and t = (n_y, −n_x), for a disk–line contact."""
    p, b = _problems()
    nlgs.prepare_local_problems(p, b, _start(b, gap=[0.0, 0.0]), DT, THETA)
    np.testing.assert_allclose(p.inv_mn, [0.1 + 0.05, 0.1 + 0.6 ** 2 * 0.01], rtol=1e-15)
    np.testing.assert_allclose(p.inv_mt, [0.1 + 0.05 + 1.0 * 0.2 + 1.5 ** 2 * 0.125,
                                          0.1 + 1.0 * 0.2 + 0.8 ** 2 * 0.01], rtol=1e-15)
    np.testing.assert_allclose(p.inv_mr, [0.2 + 0.125, 0.2], rtol=1e-15)


def test_tangential_and_rolling_targets_reverse_the_start_velocities_by_restitution():
    """u_t* = −ρ_t u_t⁻ and w* = −ρ_w ω⁻ (2.39, 2.65), the relative velocities at the start
    of the step: pair u_t⁻ = −1.5 m/s, ω⁻ = 0.5 rad/s; disk–line u_t⁻ = −0.5, ω⁻ = 0.3."""
    p, b = _problems()
    nlgs.prepare_local_problems(p, b, _start(b, gap=[0.0, 0.0], restitution=[0.0, 0.4, 0.2]),
                                DT, THETA)
    np.testing.assert_allclose(p.ut_target, [-0.4 * -1.5, -0.4 * -0.5], rtol=1e-14)
    np.testing.assert_allclose(p.w_target, [-0.2 * 0.5, -0.2 * 0.3], rtol=1e-14)


def test_without_restitution_the_gap_may_close_but_an_overlap_is_not_pushed_out():
    """u_min = −max(g + Δt(1−θ)u_n⁻, 0)/(θΔt); every contact is active and keeps its warm
    start. Pair: g = 1 cm, u_n⁻ = 2 m/s; disk–line: an overlap of 2 mm that the first half of
    the step does not open (u_n⁻ = 1.9 m/s), so u_min = 0."""
    p, b = _problems()
    nlgs.prepare_local_problems(p, b, _start(b, gap=[0.01, -0.002]), DT, THETA)
    np.testing.assert_allclose(p.u_min, [-(0.01 + DT * 0.5 * 2.0) / (0.5 * DT), 0.0],
                               rtol=1e-12)
    assert p.active.all()
    np.testing.assert_array_equal(p.impulse, 1.0)


def test_with_restitution_only_a_contact_predicted_to_close_is_active():
    """ρ_n > 0 (2.39): the pair, predicted to close within the step, is active with
    ū_n = u_n⁺ + ρ_n u_n⁻ ≥ 0, so u_min = max(−ρ_n u_n⁻, 0); the disk–line contact, predicted
    open, is inactive and its warm-start impulse is cleared."""
    p, b = _problems()
    start = _start(b, gap=[0.0005, 0.0005], restitution=0.5)
    start.v[:] = [[-2.0, 0.0], [2.0, 0.0]]  # u_n⁻ = −4 m/s: the pair approaches
    nlgs.prepare_local_problems(p, b, start, DT, THETA)
    # predicted gap of the pair: 0.5 mm + Δt((1−θ)(−4) + θ(2)) < 0 → active; disk–line: opens
    np.testing.assert_array_equal(p.active, [True, False])
    assert p.u_min[0] == pytest.approx(2.0)
    np.testing.assert_array_equal(p.impulse[0], 1.0)
    np.testing.assert_array_equal(p.impulse[1], 0.0)


def test_a_bonded_contact_keeps_its_distance_however_far_apart():
    """A bond (2.70): active with ū_n ≥ 0, u_min = 0, even with a gap and restitution."""
    p, b = _problems()
    nlgs.prepare_local_problems(p, b, _start(b, gap=[0.5, 0.5], bonded=[True, True],
                                             restitution=0.5), DT, THETA)
    np.testing.assert_array_equal(p.active, [True, True])
    np.testing.assert_array_equal(p.u_min, [0.0, 0.0])


def test_warm_start_applies_the_active_contacts_impulses_to_both_bodies():
    """The pair's impulse (N n + T t, moment S) on disk 0 and its opposite on disk 1 (momentum
    kept); the disk–line contact, inactive, changes nothing."""
    p, b = _problems()
    p.impulse[:] = [[2.0, 0.5, 0.1], [3.0, 1.0, 0.0]]
    p.active[:] = [True, False]
    v0, w0, line0 = b.v.copy(), b.omega.copy(), b.line_v.copy()
    nlgs.warm_start(p, b)
    push = 2.0 * np.array([1.0, 0.0]) + 0.5 * np.array([0.0, -1.0])  # t = (n_y, −n_x)
    np.testing.assert_allclose(b.v[0], v0[0] + INV_MASS[0] * push, rtol=1e-15)
    np.testing.assert_allclose(b.v[1], v0[1] - INV_MASS[1] * push, rtol=1e-15)
    assert b.omega[0] == pytest.approx(w0[0] + INV_INERTIA[0] * (1.0 * 0.5 + 0.1), rel=1e-15)
    assert b.omega[1] == pytest.approx(w0[1] + INV_INERTIA[1] * (1.5 * 0.5 - 0.1), rel=1e-15)
    np.testing.assert_allclose((b.v / INV_MASS[:, None]).sum(axis=0),
                               (v0 / INV_MASS[:, None]).sum(axis=0), atol=1e-12)
    np.testing.assert_array_equal(b.line_v, line0)


def test_warm_start_on_a_line_moves_the_line_along_its_free_axes_only():
    p, b = _problems()
    p.impulse[:] = [[0.0, 0.0, 0.0], [3.0, 1.0, 0.0]]
    p.active[:] = [False, True]
    line0 = b.line_v.copy()
    nlgs.warm_start(p, b)
    push = 3.0 * np.array([0.6, 0.8]) + 1.0 * np.array([0.8, -0.6])
    np.testing.assert_allclose(b.line_v[0], line0[0] - LINE_INV_MASS[0] * push, rtol=1e-15)
    assert b.line_v[0, 1] == 0.0  # imposed axis
