"""A Verlet list of candidate pairs: detect once with a skin, re-filter while nothing moved far.

The cell detection (:mod:`slidesim.engine.detect`) finds every pair with gap < alert. Run with
alert + skin, its pairs contain every pair whose gap is below alert later, as long as

    alert_now + d_i + d_j ≤ alert_built + skin

where d_i is how far disk i has moved since (a pair's gap changes by at most d_i + d_j; a
disk's gap to a segment by at most d_i plus how far the segment's end points moved, the
distance to a segment being 1-Lipschitz in its end points). Until then a step only re-tests the
listed pairs (one pass over them, no grid), with the same arithmetic as the detection kernels:
the pairs kept, their order (by pair key) and their gaps, normals and shifts are the ones a
fresh detection gives, bit for bit. Scenes at rest (a slab under a rising water table) detect
once; in a flow the list is rebuilt every few steps.

Bonds, erosion and line removal change the disk or segment arrays: the list is rebuilt whenever
the numbers of disks or segments or any radius differ from those it was built with.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine.detect import Candidates, allocate, detect_disk_pairs, detect_disk_segments
from slidesim.engine.detect import disk_segment_gap, make_grid
from slidesim.state import DISK_DISK

SKIN_FRACTION = 0.25
"""Skin of the list, as a fraction of the smallest radius (dimensionless). A larger skin lists
more pairs for every step to re-test, a smaller one rebuilds more often in a flow; the results
do not depend on it (the same bits for any skin). 0.25 is a first choice, not a tuned one: on
the quick Jiufengershan case it halves the detection's cost (docs/benchmarks.md, "Where a quick
run's time goes"); other values have not been measured."""

SAFETY = 1e-9
"""Relative margin on the reuse test, so that rounding at the list's edge never drops a pair."""


@njit(cache=True)
def largest_displacement(x, x_built) -> float:
    """max_k |x_k − x_built_k| (m)."""
    best = 0.0
    for k in range(x.shape[0]):
        dx = x[k, 0] - x_built[k, 0]
        dy = x[k, 1] - x_built[k, 1]
        d2 = dx * dx + dy * dy
        if d2 > best:
            best = d2
    return np.sqrt(best)


@njit(cache=True)
def refilter(li, lj, lkind, x, r, alert, seg_a, seg_b, periodic, period, out) -> int:
    """The listed pairs with gap < alert, in list order, written into ``out`` (a
    :class:`~slidesim.engine.detect.Candidates` of capacity ≥ len(li)); returns how many.

    Disk pairs repeat :func:`~slidesim.engine.detect.detect_disk_pairs`' test and geometry,
    disk–segment pairs :func:`~slidesim.engine.detect.detect_disk_segments`' (bounding box,
    :func:`~slidesim.engine.detect.disk_segment_gap`, normals), operation for operation.
    """
    found = 0
    for m in range(li.shape[0]):
        a = li[m]
        b = lj[m]
        if lkind[m] == DISK_DISK:
            ddx = x[a, 0] - x[b, 0]
            shift = 0.0
            if periodic:
                shift = period * np.floor(ddx / period + 0.5)
                ddx -= shift
            ddy = x[a, 1] - x[b, 1]
            reach = r[a] + r[b] + alert
            dist2 = ddx * ddx + ddy * ddy
            if dist2 >= reach * reach:
                continue
            dist = np.sqrt(dist2)
            gap = dist - r[a] - r[b]
            if gap < alert:
                out.i[found] = a
                out.j[found] = b
                out.kind[found] = lkind[m]
                if dist > 0.0:
                    out.normal[found, 0] = ddx / dist
                    out.normal[found, 1] = ddy / dist
                else:
                    out.normal[found, 0] = 0.0
                    out.normal[found, 1] = 1.0
                out.gap[found] = gap
                out.shift[found] = shift
                found += 1
            continue
        ax, ay = seg_a[b, 0], seg_a[b, 1]
        bx, by = seg_b[b, 0], seg_b[b, 1]
        reach = r[a] + alert
        px = x[a, 0]
        py = x[a, 1]
        if py < min(ay, by) - reach or py > max(ay, by) + reach:
            continue
        if not periodic and (px < min(ax, bx) - reach or px > max(ax, bx) + reach):
            continue
        ex = bx - ax
        ey = by - ay
        elen = np.sqrt(ex * ex + ey * ey)
        gap, dx, dy, shift = disk_segment_gap(px, py, r[a], ax, ay, bx, by, periodic, period)
        if gap < alert:
            dist = gap + r[a]
            out.i[found] = a
            out.j[found] = b
            out.kind[found] = lkind[m]
            if dist > 1e-12 * elen:
                out.normal[found, 0] = dx / dist
                out.normal[found, 1] = dy / dist
            else:
                out.normal[found, 0] = -ey / elen
                out.normal[found, 1] = ex / elen
            out.gap[found] = gap
            out.shift[found] = shift
            found += 1
    return found


class CandidateList:
    """The pairs of one detection with alert + skin, sorted by pair key, and what they were
    built from (positions, radii, segment end points: m)."""

    def __init__(self, i, j, kind, x, r, seg_a, seg_b, threshold: float,
                 periodic_x: tuple[float, float] | None):
        n_disks, n_segments = len(r), len(seg_a)
        width = np.int64(n_disks + n_segments)
        second = np.where(kind == DISK_DISK, j, n_disks + j).astype(np.int64)
        order = np.argsort(i.astype(np.int64) * width + second, kind="stable")
        self.i, self.j, self.kind = i[order], j[order], kind[order]
        self.x = x.copy()
        self.r = r.copy()
        self.seg_a = seg_a.copy()
        self.seg_b = seg_b.copy()
        self.threshold = threshold  # m: every pair with gap < threshold at build time is listed
        self.periodic_x = periodic_x

    def covers(self, x, r, seg_a, seg_b, alert: float,
               periodic_x: tuple[float, float] | None) -> bool:
        """Whether every pair with gap < ``alert`` now is among the listed ones."""
        if periodic_x != self.periodic_x:
            return False
        if len(r) != len(self.r) or len(seg_a) != len(self.seg_a):
            return False
        if not np.array_equal(r, self.r):
            return False
        disk_move = largest_displacement(x, self.x) if len(r) else 0.0
        seg_move = 0.0
        if len(seg_a):
            seg_move = max(largest_displacement(seg_a, self.seg_a),
                           largest_displacement(seg_b, self.seg_b))
        need = alert + 2.0 * disk_move
        if len(seg_a):
            need = max(need, alert + disk_move + seg_move)
        return need * (1.0 + SAFETY) < self.threshold


class Detector:
    """Candidate pairs of a scene, step after step: the cell detection with a skin, re-filtered
    while the list covers the scene (:class:`CandidateList`). Owns the output buffers and grows
    them on overflow (never a silent truncation).

    ``skin_fraction``: the skin as a fraction of the smallest radius; 0 detects afresh at every
    call. Either way a call returns the same candidates, bit for bit, in pair-key order.
    ``builds`` and ``reuses`` count the calls that ran the cell detection and those that did not.
    """

    def __init__(self, capacity: int = 1024, skin_fraction: float = SKIN_FRACTION):
        self.buffers = allocate(capacity)
        self.skin_fraction = float(skin_fraction)
        self.listed: CandidateList | None = None
        self.builds = 0
        self.reuses = 0

    def detect(self, x, r, seg_a, seg_b, alert: float,
               periodic_x: tuple[float, float] | None) -> Candidates:
        """All disk–disk and disk–segment candidates with gap < alert (views of the buffers),
        sorted by pair key (:func:`slidesim.step.pair_keys`)."""
        if len(r) == 0:
            return allocate(0)
        listed = self.listed
        if (listed is None or self.skin_fraction == 0.0
                or not listed.covers(x, r, seg_a, seg_b, alert, periodic_x)):
            threshold = alert + self.skin_fraction * float(r.min())
            cells = self._cells(x, r, seg_a, seg_b, threshold, periodic_x)
            listed = CandidateList(cells.i, cells.j, cells.kind, x, r, seg_a, seg_b, threshold,
                                   periodic_x)
            self.listed = listed
            self.builds += 1
        else:
            self.reuses += 1
        if len(self.buffers.i) < len(listed.i):
            self.buffers = allocate(int(len(listed.i) * 1.5) + 1024)
        period = (periodic_x[1] - periodic_x[0]) if periodic_x is not None else 0.0
        found = refilter(listed.i, listed.j, listed.kind, x, r, alert, seg_a, seg_b,
                         periodic_x is not None, period, self.buffers)
        return Candidates(*(buf[:found] for buf in self.buffers))

    def _cells(self, x, r, seg_a, seg_b, alert: float,
               periodic_x: tuple[float, float] | None) -> Candidates:
        """The cell detection at ``alert``, in the kernels' order (views of the buffers)."""
        grid = make_grid(x, r, alert, periodic_x)
        period = (periodic_x[1] - periodic_x[0]) if periodic_x is not None else 0.0
        while True:
            found = detect_disk_pairs(x, r, alert, grid, period, self.buffers)
            if found <= len(self.buffers.i):
                found = detect_disk_segments(x, r, alert, seg_a, seg_b, periodic_x is not None,
                                             period, self.buffers, found)
            if found <= len(self.buffers.i):
                return Candidates(*(buf[:found] for buf in self.buffers))
            self.buffers = allocate(int(found * 1.5) + 1024)
