"""Contact detection against a brute-force reference, open and periodic boxes."""

import numpy as np
import pytest

from slidesim.engine.neighbour_list import Detector
from slidesim.state import DISK_DISK, DISK_LINE


def brute_pairs(x, r, alert, period=None):
    pairs = {}
    for a in range(len(r)):
        for b in range(a + 1, len(r)):
            d = x[a] - x[b]
            if period is not None:
                d[0] -= period * np.floor(d[0] / period + 0.5)
            gap = np.hypot(*d) - r[a] - r[b]
            if gap < alert:
                pairs[(a, b)] = gap
    return pairs


@pytest.mark.parametrize("periodic", [False, True])
def test_disk_pairs_match_brute_force(periodic):
    rng = np.random.default_rng(3)
    n = 400
    width = 30.0
    x = np.column_stack([rng.uniform(0, width, n), rng.uniform(0, 20, n)])
    r = rng.uniform(0.3, 0.9, n)
    alert = 0.2
    found = Detector(capacity=8).detect(x, r, np.zeros((0, 2)), np.zeros((0, 2)), alert,
                                        (0.0, width) if periodic else None)
    got = {(int(a), int(b)): g for a, b, g, k in zip(found.i, found.j, found.gap, found.kind)
           if k == DISK_DISK}
    ref = brute_pairs(x, r, alert, width if periodic else None)
    assert set(got) == set(ref)
    for key, gap in ref.items():
        assert got[key] == pytest.approx(gap, abs=1e-12)
    # normals are unit vectors from j to i
    assert np.allclose(np.linalg.norm(found.normal, axis=1), 1.0)


def test_periodic_pairs_across_the_boundary_have_an_image_shift():
    x = np.array([[0.4, 1.0], [9.7, 1.0]])
    r = np.array([0.5, 0.5])
    found = Detector().detect(x, r, np.zeros((0, 2)), np.zeros((0, 2)), 0.1, (0.0, 10.0))
    assert found.i.tolist() == [0] and found.j.tolist() == [1]
    assert found.gap[0] == pytest.approx((0.4 + 10.0 - 9.7) - 1.0)
    assert found.shift[0] == pytest.approx(-10.0)
    assert found.normal[0] == pytest.approx([1.0, 0.0])


def test_disk_segment_contacts_interior_and_end():
    x = np.array([[0.0, 0.55], [2.3, 0.1], [5.0, 3.0]])
    r = np.array([0.5, 0.25, 0.5])
    a = np.array([[-1.0, 0.0]])
    b = np.array([[2.0, 0.0]])
    found = Detector().detect(x, r, a, b, 0.1, None)
    lines = {int(i): (g, n) for i, g, n, k in zip(found.i, found.gap, found.normal, found.kind)
             if k == DISK_LINE}
    # disk 0 above the interior: the segment's normal; disk 1 beyond the end point (2, 0):
    # radial normal, gap √0.1 − 0.25; disk 2 is far away
    assert set(lines) == {0, 1}
    assert lines[0][0] == pytest.approx(0.05)
    assert lines[0][1] == pytest.approx([0.0, 1.0])
    assert lines[1][0] == pytest.approx(np.sqrt(0.1) - 0.25)
    assert lines[1][1] == pytest.approx(np.array([0.3, 0.1]) / np.sqrt(0.1))


def test_buffers_grow_instead_of_truncating():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, (300, 2))
    r = np.full(300, 0.5)
    detector = Detector(capacity=4)
    found = detector.detect(x, r, np.zeros((0, 2)), np.zeros((0, 2)), 0.05, None)
    assert len(found.i) == len(brute_pairs(x, r, 0.05))
    assert len(detector.buffers.i) >= len(found.i)
