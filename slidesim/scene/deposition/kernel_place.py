"""Deposition kernels that place disks: the lowest valid position of a disk, retiring objects
no disk can touch any more, the start of a domain and the deposition loop itself."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slidesim.scene.deposition.kernel_grid import (_arc_free, _cell, _insert_active, _insert_all,
                                                 _is_valid, _remove_active)
from slidesim.scene.deposition.layout import _DONE_FULL, _DONE_TARGET, _NEED_MORE, _OVERFLOW


@njit(cache=True)
def _lowest_position(r, st, w, g, p):
    """Lowest valid centre for a disk of radius r touching two objects: (found, x, y)."""
    rho = r + p.gap
    best_x, best_y = 0.0, np.inf
    # rows bottom-up: an object in row gy has y >= y0 + gy h, so its candidates have
    # y >= y0 + (gy - 1) h (R_i <= h); stop once that is above the best valid candidate
    for row in range(g.ny):
        if g.y0 + (row - 1) * g.h >= best_y:
            break
        inext = st.rhead[row]
        while inext != -1:
            i = inext
            inext = st.rnext[i]
            xi, yi = st.x[i, 0], st.x[i, 1]
            Ri = st.r[i] + rho
            if yi - Ri >= best_y:
                continue
            ki = st.kind[i]
            cx, cy = _cell(xi, yi, g)
            # disk-disk (vertices are disks of radius 0)
            for gx in range(max(cx - 2, 0), min(cx + 3, g.nx)):
                for gy in range(max(cy - 2, 0), min(cy + 3, g.ny)):
                    j = st.head_act[gx * g.ny + gy]
                    while j != -1:
                        if j > i:
                            Rj = st.r[j] + rho
                            if max(yi - Ri, st.x[j, 1] - Rj) < best_y:
                                dx, dy = st.x[j, 0] - xi, st.x[j, 1] - yi
                                d2 = dx * dx + dy * dy
                                if d2 < (Ri + Rj) * (Ri + Rj) and d2 > 0.0:
                                    d = math.sqrt(d2)
                                    a = (Ri * Ri - Rj * Rj + d2) / (2.0 * d)
                                    h2 = Ri * Ri - a * a
                                    if h2 >= 0.0:
                                        hh = math.sqrt(h2)
                                        ex, ey = dx / d, dy / d
                                        mx, my = xi + a * ex, yi + a * ey
                                        need = ki != 0 and st.kind[j] != 0
                                        for sgn in (-1.0, 1.0):
                                            px = mx - sgn * hh * ey
                                            py = my + sgn * hh * ex
                                            if py < best_y and _is_valid(px, py, r, need, st, w, g, p):
                                                best_x, best_y = px, py
                        j = st.anext[j]
            # disk-wall: circle (x_i, R_i) against the walls offset by rho
            st.counters[3] += 1
            stamp = st.counters[3]
            for gx in range(max(cx - 1, 0), min(cx + 2, g.nx)):
                for gy in range(max(cy - 1, 0), min(cy + 2, g.ny)):
                    c = gx * g.ny + gy
                    for q in range(w.cell_start[c], w.cell_start[c + 1]):
                        s = w.cell_ids[q]
                        if st.seg_stamp[s] == stamp:
                            continue
                        st.seg_stamp[s] = stamp
                        if ki != 0 and (st.vseg[i, 0] == s or st.vseg[i, 1] == s):
                            continue  # a segment and its own end are one contact
                        ax, ay = w.seg_a[s, 0], w.seg_a[s, 1]
                        ux, uy = w.seg_b[s, 0] - ax, w.seg_b[s, 1] - ay
                        L = math.sqrt(ux * ux + uy * uy)
                        ux, uy = ux / L, uy / L
                        nsides = 1 if w.sided[s] == 1 else 2
                        for side in range(nsides):
                            off = rho if side == 0 else -rho
                            qx, qy = ax - off * uy, ay + off * ux  # left normal (-uy, ux)
                            wx, wy = qx - xi, qy - yi
                            bq = wx * ux + wy * uy
                            cq = wx * wx + wy * wy - Ri * Ri
                            disc = bq * bq - cq
                            if disc < 0.0:
                                continue
                            sq = math.sqrt(disc)
                            for t in (-bq - sq, -bq + sq):
                                if t < 0.0 or t > L:
                                    continue
                                px, py = qx + t * ux, qy + t * uy
                                if py < best_y and _is_valid(px, py, r, ki != 0, st, w, g, p):
                                    best_x, best_y = px, py
    # wall-wall corners
    for k in range(w.pair_i.shape[0]):
        s1, s2 = w.pair_i[k], w.pair_j[k]
        a1x, a1y = w.seg_a[s1, 0], w.seg_a[s1, 1]
        u1x, u1y = w.seg_b[s1, 0] - a1x, w.seg_b[s1, 1] - a1y
        L1 = math.sqrt(u1x * u1x + u1y * u1y)
        u1x, u1y = u1x / L1, u1y / L1
        a2x, a2y = w.seg_a[s2, 0], w.seg_a[s2, 1]
        u2x, u2y = w.seg_b[s2, 0] - a2x, w.seg_b[s2, 1] - a2y
        L2 = math.sqrt(u2x * u2x + u2y * u2y)
        u2x, u2y = u2x / L2, u2y / L2
        det = u1x * (-u2y) - u1y * (-u2x)
        if abs(det) < 1e-12:
            continue
        n1 = 1 if w.sided[s1] == 1 else 2
        n2 = 1 if w.sided[s2] == 1 else 2
        for side1 in range(n1):
            o1 = rho if side1 == 0 else -rho
            q1x, q1y = a1x - o1 * u1y, a1y + o1 * u1x
            for side2 in range(n2):
                o2 = rho if side2 == 0 else -rho
                q2x, q2y = a2x - o2 * u2y, a2y + o2 * u2x
                # q1 + t1 u1 = q2 + t2 u2
                bx, by = q2x - q1x, q2y - q1y
                t1 = (bx * (-u2y) - by * (-u2x)) / det
                t2 = (u1x * by - u1y * bx) / det
                if t1 < 0.0 or t1 > L1 or t2 < 0.0 or t2 > L2:
                    continue
                px, py = q1x + t1 * u1x, q1y + t1 * u1y
                if py < best_y and _is_valid(px, py, r, True, st, w, g, p):
                    best_x, best_y = px, py
    return best_y < np.inf, best_x, best_y


@njit(cache=True)
def _retire_near(x, y, rnew, st, w, g, p):
    """Re-examine the active objects that a new disk at (x, y) may have covered."""
    cx, cy = _cell(x, y, g)
    for gx in range(max(cx - 2, 0), min(cx + 3, g.nx)):
        for gy in range(max(cy - 2, 0), min(cy + 3, g.ny)):
            j = st.head_act[gx * g.ny + gy]
            while j != -1:
                nxt = st.anext[j]
                reach = st.r[j] + rnew + 2.0 * (p.r_probe + p.gap)
                dx, dy = st.x[j, 0] - x, st.x[j, 1] - y
                if dx * dx + dy * dy < reach * reach and not _arc_free(j, st, w, g, p):
                    _remove_active(j, st, g)
                j = nxt


@njit(cache=True)
def _start(n_vertices, st, w, g, p):
    """Insert the vertices (already in x, r, kind, vseg) and keep those that can be touched."""
    for i in range(n_vertices):
        _insert_all(i, st, g)
    st.counters[0] = n_vertices
    for i in range(n_vertices):
        if _arc_free(i, st, w, g, p):
            _insert_active(i, st, g)


@njit(cache=True)
def _deposit_kernel(radii, st, w, g, p):
    """Place disks of the given radii in order (SPEC §4). Returns (radii used, status)."""
    cap = st.r.shape[0]
    for q in range(radii.shape[0]):
        r = radii[q]
        found, px, py = _lowest_position(r, st, w, g, p)
        if not found:
            st.counters[2] += 1
            if st.counters[2] >= p.max_misses:
                return q + 1, _DONE_FULL
            continue
        n = st.counters[0]
        if n >= cap:
            return q, _OVERFLOW
        st.x[n, 0], st.x[n, 1] = px, py
        st.r[n] = r
        st.kind[n] = 0
        st.counters[0] = n + 1
        st.counters[1] += 1
        st.counters[2] = 0
        st.area[0] += math.pi * r * r
        _insert_all(n, st, g)
        _retire_near(px, py, r, st, w, g, p)
        if _arc_free(n, st, w, g, p):
            _insert_active(n, st, g)
        if st.area[0] >= p.target_area:
            return q + 1, _DONE_TARGET
    return radii.shape[0], _NEED_MORE
