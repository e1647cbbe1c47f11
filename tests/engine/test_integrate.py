"""The integration kernels of slidesim.engine.integrate: the θ-method update of positions,
rotations and lines (SPEC §2 step 4) and the end-of-step gaps."""

import numpy as np
import pytest

from slidesim.engine import integrate
from slidesim.state import DISK_DISK, DISK_LINE

DT, THETA = 0.01, 0.5


def test_positions_and_rotations_follow_the_theta_method():
    """x⁺ = x⁻ + Δt((1−θ)v⁻ + θv⁺), θ⁺ = θ⁻ + Δt((1−θ)ω⁻ + θω⁺)."""
    x = np.array([[1.0, 2.0], [-3.0, 0.5]])
    rot = np.array([0.1, -0.2])
    v_minus = np.array([[1.0, 0.0], [0.0, -2.0]])
    v_plus = np.array([[3.0, 1.0], [0.0, 0.0]])
    integrate.update_positions(x, rot, v_minus, v_plus, np.array([1.0, 0.0]),
                               np.array([3.0, -4.0]), DT, THETA, False, 0.0, 1.0)
    np.testing.assert_allclose(x, [[1.0 + DT * 2.0, 2.0 + DT * 0.5], [-3.0, 0.5 - DT * 1.0]],
                               rtol=1e-15)
    np.testing.assert_allclose(rot, [0.1 + DT * 2.0, -0.2 - DT * 2.0], rtol=1e-14)


def test_fully_implicit_step_uses_the_end_velocity_only():
    x = np.zeros((1, 2))
    rot = np.zeros(1)
    integrate.update_positions(x, rot, np.array([[5.0, 5.0]]), np.array([[1.0, -1.0]]),
                               np.array([5.0]), np.array([2.0]), DT, 1.0, False, 0.0, 1.0)
    np.testing.assert_allclose(x, [[DT, -DT]])
    assert rot[0] == pytest.approx(2.0 * DT)


def test_a_periodic_domain_wraps_the_positions_into_its_period():
    """x wraps into [x0, x0 + period): a disk leaving at the right comes back at the left."""
    x = np.array([[9.99, 0.0], [-10.0, 0.0]])
    v = np.array([[2.0, 0.0], [-1.0, 0.0]])
    integrate.update_positions(x, np.zeros(2), v, v, np.zeros(2), np.zeros(2), DT, THETA, True,
                               -10.0, 20.0)
    np.testing.assert_allclose(x[:, 0], [-10.0 + 0.01, 10.0 - 0.01], atol=1e-12)


def test_lines_translate_with_their_body_and_keep_their_displacement():
    """Two bodies: body 0 owns segments 0 and 2, body 1 segment 1."""
    seg_a = np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 1.0]])
    seg_b = seg_a + [1.0, 0.0]
    body = np.array([0, 1, 0], np.int32)
    displacement = np.array([[0.5, 0.0], [0.0, 0.0]])
    v_minus = np.array([[1.0, 0.0], [0.0, 0.0]])
    v_plus = np.array([[3.0, 0.0], [0.0, -2.0]])
    a0, b0 = seg_a.copy(), seg_b.copy()
    integrate.update_lines(seg_a, seg_b, body, displacement, v_minus, v_plus, DT, THETA)
    step = np.array([[2.0 * DT, 0.0], [0.0, -1.0 * DT]])
    np.testing.assert_allclose(seg_a, a0 + step[body], rtol=1e-15)
    np.testing.assert_allclose(seg_b, b0 + step[body], rtol=1e-15)
    np.testing.assert_allclose(displacement, [[0.5 + 2.0 * DT, 0.0], [0.0, -DT]], rtol=1e-15)


def test_gaps_of_a_disk_pair_a_disk_on_a_line_and_a_pair_across_the_period():
    x = np.array([[0.0, 0.0], [2.5, 0.0], [9.0, 3.0]])
    r = np.array([1.0, 1.0, 0.5])
    seg_a = np.array([[-5.0, -1.2]])
    seg_b = np.array([[5.0, -1.2]])
    i = np.array([0, 0, 0], np.int32)
    j = np.array([1, 0, 2], np.int32)
    kind = np.array([DISK_DISK, DISK_LINE, DISK_DISK], np.int8)
    gaps = integrate.contact_gaps(x, r, seg_a, seg_b, i, j, kind, False, 1.0)
    np.testing.assert_allclose(gaps, [0.5, 0.2, np.hypot(9.0, 3.0) - 1.5], rtol=1e-14)
    periodic = integrate.contact_gaps(x, r, seg_a, seg_b, i, j, kind, True, 10.0)
    np.testing.assert_allclose(periodic, [0.5, 0.2, np.hypot(1.0, 3.0) - 1.5], rtol=1e-14)
