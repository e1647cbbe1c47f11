"""The Verlet list of candidates gives what a fresh detection gives, bit for bit, and rebuilds
exactly when its skin no longer covers the moves; the contact-list kernels match NumPy."""

import numpy as np
import pytest

from slidesim.engine import contact_list
from slidesim.engine.neighbour_list import Detector
from slidesim.state import DISK_DISK, DISK_LINE


def _scene(rng, n=300, width=30.0):
    x = np.column_stack([rng.uniform(0, width, n), rng.uniform(0.6, 20, n)])
    r = rng.uniform(0.3, 0.9, n)
    seg_a = np.array([[-1.0, 0.0], [width + 1.0, 0.0], [12.0, 5.0]])
    seg_b = np.array([[width + 1.0, 0.0], [width + 1.0, 25.0], [18.0, 9.0]])
    return x, r, seg_a, seg_b


def _same(got, ref):
    for name in ("i", "j", "kind", "normal", "gap", "shift"):
        a, b = getattr(got, name), getattr(ref, name)
        assert a.shape == b.shape and np.array_equal(a, b), name


@pytest.mark.parametrize("periodic", [None, (0.0, 30.0)])
def test_reused_list_gives_the_fresh_detection_bit_for_bit(periodic):
    """Random moves of every size, the lines moving too: at each call the listed detector
    returns exactly the candidates (order, gaps, normals, shifts) of a detector that detects
    afresh, and it ran the cell detection only when the moves outgrew its skin."""
    rng = np.random.default_rng(11)
    x, r, seg_a, seg_b = _scene(rng)
    listed, fresh = Detector(capacity=16), Detector(skin_fraction=0.0)
    calls = 60
    for call in range(calls):
        step = 0.002 if call % 10 else 0.08  # mostly small moves, now and then a large one
        x = x + rng.normal(0.0, step, x.shape)
        if periodic is not None:
            x[:, 0] %= periodic[1]
        seg_a = seg_a + [0.001, 0.0]
        seg_b = seg_b + [0.001, 0.0]
        alert = 0.1 + 0.02 * rng.random()
        _same(listed.detect(x, r, seg_a, seg_b, alert, periodic),
              fresh.detect(x, r, seg_a, seg_b, alert, periodic))
    assert fresh.builds == calls
    assert 1 < listed.builds < calls / 2
    assert listed.builds + listed.reuses == calls


def test_candidates_come_sorted_by_pair_key():
    rng = np.random.default_rng(2)
    x, r, seg_a, seg_b = _scene(rng)
    found = Detector().detect(x, r, seg_a, seg_b, 0.2, None)
    second = np.where(found.kind == DISK_DISK, found.j, len(r) + found.j)
    key = found.i.astype(np.int64) * (len(r) + len(seg_a)) + second
    assert np.all(np.diff(key) > 0)
    assert (found.kind == DISK_LINE).any() and (found.kind == DISK_DISK).any()


def test_a_change_of_radii_or_of_the_disk_count_rebuilds_the_list():
    rng = np.random.default_rng(5)
    x, r, seg_a, seg_b = _scene(rng)
    detector = Detector()
    detector.detect(x, r, seg_a, seg_b, 0.1, None)
    detector.detect(x, r, seg_a, seg_b, 0.1, None)
    assert (detector.builds, detector.reuses) == (1, 1)
    bigger = r.copy()
    bigger[7] *= 1.5
    got = detector.detect(x, bigger, seg_a, seg_b, 0.1, None)
    assert detector.builds == 2
    _same(got, Detector(skin_fraction=0.0).detect(x, bigger, seg_a, seg_b, 0.1, None))
    got = detector.detect(x[:-5], bigger[:-5], seg_a, seg_b, 0.1, None)
    assert detector.builds == 3
    assert got.i.max() < len(r) - 5


def test_a_larger_alert_than_the_skin_covers_rebuilds():
    rng = np.random.default_rng(8)
    x, r, seg_a, seg_b = _scene(rng)
    detector = Detector(skin_fraction=0.25)
    detector.detect(x, r, seg_a, seg_b, 0.05, None)
    wide_alert = 0.05 + 0.25 * r.min() * 1.01
    wide = detector.detect(x, r, seg_a, seg_b, wide_alert, None)
    assert detector.builds == 2
    _same(wide, Detector(skin_fraction=0.0).detect(x, r, seg_a, seg_b, wide_alert, None))


def test_warm_start_and_bond_positions_match_numpy():
    rng = np.random.default_rng(4)
    previous = np.unique(rng.integers(0, 5000, 800))
    key = np.unique(rng.integers(0, 5000, 900))
    impulse = rng.normal(size=(len(previous), 3))
    got = contact_list.warm_start(key, previous, impulse)
    ref = np.zeros((len(key), 3))
    where = np.minimum(np.searchsorted(previous, key), len(previous) - 1)
    same = previous[where] == key
    ref[same] = impulse[where[same]]
    assert np.array_equal(got, ref) and same.any() and not same.all()
    wanted = rng.choice(np.r_[key[::3], [-1, 99999]], 200)
    pos = contact_list.positions(key, wanted)
    assert np.array_equal(pos >= 0, np.isin(wanted, key))
    assert np.array_equal(key[pos[pos >= 0]], wanted[pos >= 0])
    assert np.all(contact_list.warm_start(key, previous[:0], impulse[:0]) == 0.0)
    assert np.all(contact_list.positions(key[:0], wanted) == -1)


def test_pair_parameters_read_the_tables_by_the_bodies_groups():
    rng = np.random.default_rng(6)
    disk_group = rng.integers(0, 3, 50).astype(np.int32)
    segment_group = np.array([3, 4], np.int32)
    tables = [rng.random((5, 5)) for _ in range(5)]
    i = rng.integers(0, 50, 200).astype(np.int32)
    kind = np.where(rng.random(200) < 0.3, DISK_LINE, DISK_DISK).astype(np.int8)
    j = np.where(kind == DISK_DISK, rng.integers(0, 50, 200), rng.integers(0, 2, 200)).astype(np.int32)
    mu_s, mu_r, restitution = contact_list.pair_parameters(i, j, kind, disk_group, segment_group,
                                                           *tables)
    gj = np.where(kind == DISK_DISK, disk_group[j], segment_group[np.where(kind == DISK_DISK, 0, j)])
    gi = disk_group[i]
    assert np.array_equal(mu_s, tables[0][gi, gj]) and np.array_equal(mu_r, tables[1][gi, gj])
    assert np.array_equal(restitution, np.column_stack([t[gi, gj] for t in tables[2:]]))
