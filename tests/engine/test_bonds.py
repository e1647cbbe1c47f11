"""The bond kernels of slidesim.engine.bonds on hand-made pairs: anchors at the midpoint of the
gap, the rupture ellipse of fig. 2.17 ((δ_n / ε_n ℓ)² + (δ_t / ε_t ℓ)² > 1) for a disk pair
and a disk on a line."""

import numpy as np
import pytest

from slidesim.engine import bonds
from slidesim.state import DISK_DISK, DISK_LINE

R = np.array([1.0, 1.0])  # m
SEG_A = np.array([[-5.0, -1.0]])  # a floor y = −1 m
SEG_B = np.array([[5.0, -1.0]])


def _pair(theta0=0.0):
    """Disks 0 at (0, 0) and 1 at (−2.1, 0), a gap of 0.1 m; n from disk 1 to disk 0."""
    x = np.array([[0.0, 0.0], [-2.1, 0.0]])
    rot = np.array([theta0, 0.0])
    i, j = np.array([0], np.int32), np.array([1], np.int32)
    kind = np.array([DISK_DISK], np.int8)
    anchor_i, anchor_j = bonds.bond_anchors(x, rot, R, SEG_A, i, j, kind,
                                            np.array([[1.0, 0.0]]), np.array([0.1]),
                                            np.zeros(1))
    return x, rot, i, j, kind, anchor_i, anchor_j


def _fraction(x, rot, i, j, kind, anchor_i, anchor_j, eps_n=0.02, eps_t=0.02, length=1.0):
    return bonds.squared_rupture_fraction(x, rot, R, SEG_A, SEG_B, i, j, kind, anchor_i,
                                          anchor_j, np.array([length]), np.array([eps_n]),
                                          np.array([eps_t]), False, 1.0)[0]


def test_anchors_are_the_midpoint_of_the_gap_in_each_body_s_frame():
    """The material point (−1.05, 0), at r + g/2 from disk 0 along −n, seen from disk 0 (turned
    by π/2: its frame is rotated back) and from disk 1."""
    *_, anchor_i, anchor_j = _pair(theta0=np.pi / 2)
    np.testing.assert_allclose(anchor_i[0], [0.0, 1.05], atol=1e-15)
    np.testing.assert_allclose(anchor_j[0], [1.05, 0.0], atol=1e-15)


def test_a_new_bond_sits_at_the_centre_of_its_ellipse():
    assert _fraction(*_pair()) == pytest.approx(0.0, abs=1e-28)


def test_a_rotation_separates_the_points_tangentially():
    """Disk 0 turned by α: δ_t = 1.05 sin α, δ_n = 1.05 (1 − cos α), against ε ℓ = 2 cm."""
    x, rot, *rest = _pair()
    for alpha in (0.01, 0.03):
        rot[0] = alpha
        expected = (1.05 * (1 - np.cos(alpha)) / 0.02) ** 2 + (1.05 * np.sin(alpha) / 0.02) ** 2
        assert _fraction(x, rot, *rest) == pytest.approx(expected, rel=1e-10)
    broken = bonds.broken_bonds(x, rot, R, SEG_A, SEG_B, *rest, np.ones(1), np.full(1, 0.02),
                                np.full(1, 0.02), False, 1.0)
    assert broken.tolist() == [True]  # α = 0.03: 2.5 > 1
    rot[0] = 0.01
    assert bonds.broken_bonds(x, rot, R, SEG_A, SEG_B, *rest, np.ones(1), np.full(1, 0.02),
                              np.full(1, 0.02), False, 1.0).tolist() == [False]


def test_the_ellipse_has_its_own_normal_and_tangential_semi_axes():
    """Disk 0 moved 3 cm away along n: δ_n = 3 cm breaks the bond at ε_n ℓ = 2 cm, not at
    5 cm; the same 3 cm along t with ε_t ℓ = 5 cm does not."""
    x, rot, *rest = _pair()
    x[0, 0] += 0.03
    assert _fraction(x, rot, *rest, eps_n=0.02) == pytest.approx(2.25, rel=1e-10)
    assert _fraction(x, rot, *rest, eps_n=0.05) == pytest.approx(0.36, rel=1e-10)
    x[0] = [0.0, 0.03]
    value = _fraction(x, rot, *rest, eps_n=0.02, eps_t=0.05)
    assert 0.3 < value < 0.4  # mostly tangential: (0.03 / 0.05)² = 0.36, tilted a little


def test_a_disk_on_a_line_breaks_off_when_it_slides_past_the_ellipse():
    """Disk 0 on the floor y = −1 (gap 0): its anchor on the line is 5 m from the segment's
    end a; sliding 1 cm along the line is δ_t = 1 cm."""
    x = np.array([[0.0, 0.0], [9.0, 9.0]])
    rot = np.zeros(2)
    i, j = np.array([0], np.int32), np.array([0], np.int32)
    kind = np.array([DISK_LINE], np.int8)
    anchor_i, anchor_j = bonds.bond_anchors(x, rot, R, SEG_A, i, j, kind,
                                            np.array([[0.0, 1.0]]), np.zeros(1), np.zeros(1))
    np.testing.assert_allclose(anchor_j[0], [5.0, 0.0])
    np.testing.assert_allclose(anchor_i[0], [0.0, -1.0])
    x[0, 0] = 0.01
    assert _fraction(x, rot, i, j, kind, anchor_i, anchor_j) == pytest.approx(0.25, rel=1e-10)


def test_coincident_centres_count_as_broken():
    x, rot, *rest = _pair()
    x[0] = x[1]
    assert _fraction(x, rot, *rest) == np.inf
