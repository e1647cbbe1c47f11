"""The walls of a domain: its polygon's edges, the section lines near it, their vertices, the
segments binned into grid cells and the pairs of segments close enough to hold a disk."""

from __future__ import annotations

import numpy as np
import shapely
from numba import njit
from shapely.geometry.polygon import orient

from slidesim.scene.crosssection import CrossSection
from slidesim.scene.deposition.kernel_grid import _cell, _point_segment_distance


@njit(cache=True)
def _bin_pass(seg_a, seg_b, g, margin, counts, fill, ids, write):
    for s in range(seg_a.shape[0]):
        xlo = min(seg_a[s, 0], seg_b[s, 0]) - margin
        xhi = max(seg_a[s, 0], seg_b[s, 0]) + margin
        ylo = min(seg_a[s, 1], seg_b[s, 1]) - margin
        yhi = max(seg_a[s, 1], seg_b[s, 1]) + margin
        c0x, c0y = _cell(xlo, ylo, g)
        c1x, c1y = _cell(xhi, yhi, g)
        for gx in range(c0x, c1x + 1):
            for gy in range(c0y, c1y + 1):
                px = g.x0 + (gx + 0.5) * g.h
                py = g.y0 + (gy + 0.5) * g.h
                if _point_segment_distance(px, py, seg_a[s, 0], seg_a[s, 1],
                                           seg_b[s, 0], seg_b[s, 1]) <= margin:
                    c = gx * g.ny + gy
                    if write:
                        ids[fill[c]] = s
                        fill[c] += 1
                    else:
                        counts[c] += 1


@njit(cache=True)
def _bin_segments(seg_a, seg_b, g, margin):
    """CSR lists of the segments within ``margin`` of each cell's centre."""
    ncell = g.nx * g.ny
    counts = np.zeros(ncell, np.int64)
    dummy = np.zeros(1, np.int64)
    _bin_pass(seg_a, seg_b, g, margin, counts, dummy, dummy, False)
    start = np.zeros(ncell + 1, np.int64)
    for c in range(ncell):
        start[c + 1] = start[c] + counts[c]
    ids = np.empty(start[ncell], np.int64)
    fill = start[:-1].copy()
    _bin_pass(seg_a, seg_b, g, margin, counts, fill, ids, True)
    return start, ids


# ------------------------------------------------------------------------------ wrapper
def _domain_walls(section: CrossSection, name: str, reach: float):
    """Segments (polygon edges sided, nearby line segments two-sided) and vertices of a domain."""
    poly = orient(section.domain(name).polygon, 1.0)
    seg_a, seg_b, sided, vertices, vseg = [], [], [], [], []

    def add_chain(coords, closed, is_sided):
        c = np.asarray(coords, dtype=float)
        if closed:
            c = c[:-1]
        m = len(c)
        first = len(seg_a)
        idx = []
        nseg = m if closed else m - 1
        for k in range(nseg):
            a, b = c[k], c[(k + 1) % m]
            if np.hypot(*(b - a)) > 0:
                seg_a.append(a)
                seg_b.append(b)
                sided.append(1 if is_sided else 0)
                idx.append(len(seg_a) - 1)
            else:
                idx.append(-1)
        for k in range(m):
            before = idx[k - 1] if (closed or k > 0) else -1
            after = idx[k] if (closed or k < nseg) else -1
            vertices.append(c[k])
            vseg.append((before, after))
        return first

    for ring in [poly.exterior, *poly.interiors]:
        add_chain(ring.coords, True, True)
    near = poly.buffer(reach)
    for ln in section.lines:
        if len(ln.points) >= 2 and ln.geometry.intersects(near):
            add_chain(ln.points, False, False)
    seg_a, seg_b = np.array(seg_a), np.array(seg_b)
    return (seg_a, seg_b, np.array(sided, np.int8), np.array(vertices), np.array(vseg, np.int64), poly)


def _segment_pairs(seg_a, seg_b, distance):
    geoms = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))
    tree = shapely.STRtree(geoms)
    i, j = tree.query(geoms, predicate="dwithin", distance=distance)
    keep = i < j
    return i[keep].astype(np.int64), j[keep].astype(np.int64)
