"""Deposition kernels on the cell grids: cells, distances, validity of a position, the arcs
left free around an object, the lists of all and of active objects."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


# ------------------------------------------------------------------------------- kernels
@njit(cache=True)
def _cell(x, y, g):
    cx = int((x - g.x0) / g.h)
    cy = int((y - g.y0) / g.h)
    cx = min(max(cx, 0), g.nx - 1)
    cy = min(max(cy, 0), g.ny - 1)
    return cx, cy


@njit(cache=True)
def _point_segment_distance(px, py, ax, ay, bx, by):
    ux, uy = bx - ax, by - ay
    L2 = ux * ux + uy * uy
    t = ((px - ax) * ux + (py - ay) * uy) / L2
    t = min(max(t, 0.0), 1.0)
    dx, dy = px - (ax + t * ux), py - (ay + t * uy)
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _inside_polygon(px, py, w):
    """Even-odd ray casting over the polygon edges (sided segments, holes included)."""
    inside = False
    for s in range(w.seg_a.shape[0]):
        if w.sided[s] == 0:
            continue
        ax, ay, bx, by = w.seg_a[s, 0], w.seg_a[s, 1], w.seg_b[s, 0], w.seg_b[s, 1]
        if (ay > py) != (by > py):
            xc = ax + (py - ay) * (bx - ax) / (by - ay)
            if px < xc:
                inside = not inside
    return inside


@njit(cache=True)
def _is_valid(px, py, r, need_inside, st, w, g, p):
    """No overlap with any object (gap included, relative tolerance eps), clear of every wall,
    centre inside the polygon. (``need_inside`` is kept for the call sites; always tested.)"""
    cx, cy = _cell(px, py, g)
    for gx in range(max(cx - 1, 0), min(cx + 2, g.nx)):
        for gy in range(max(cy - 1, 0), min(cy + 2, g.ny)):
            k = st.head_all[gx * g.ny + gy]
            while k != -1:
                s = (st.r[k] + r + p.gap) * (1.0 - p.eps)
                dx, dy = px - st.x[k, 0], py - st.x[k, 1]
                if dx * dx + dy * dy < s * s:
                    return False
                k = st.next_all[k]
    c = cx * g.ny + cy
    clear = (r + p.gap) * (1.0 - p.eps)
    for q in range(w.cell_start[c], w.cell_start[c + 1]):
        s = w.cell_ids[q]
        if _point_segment_distance(px, py, w.seg_a[s, 0], w.seg_a[s, 1],
                                   w.seg_b[s, 0], w.seg_b[s, 1]) < clear:
            return False
    # Touching a placed disk does not prove the centre inside: a disk tangent to a wall can be
    # touched through the wall at its own contact point. Always test (last, so it runs rarely).
    flag = w.cell_inside[c]
    if flag >= 0:
        return flag == 1
    return _inside_polygon(px, py, w)


@njit(cache=True)
def _arc_free(i, st, w, g, p):
    """Can a probe disk of radius r_probe touch object i somewhere without overlap?"""
    xi, yi = st.x[i, 0], st.x[i, 1]
    R = st.r[i] + p.r_probe + p.gap
    angles = np.empty(520)
    na = 0
    cx, cy = _cell(xi, yi, g)
    for gx in range(max(cx - 2, 0), min(cx + 3, g.nx)):
        for gy in range(max(cy - 2, 0), min(cy + 3, g.ny)):
            k = st.head_all[gx * g.ny + gy]
            while k != -1:
                if k != i:
                    Rk = st.r[k] + p.r_probe + p.gap
                    dx, dy = st.x[k, 0] - xi, st.x[k, 1] - yi
                    D = math.sqrt(dx * dx + dy * dy)
                    if D < R + Rk:
                        if D <= 1e-12 * R:
                            if Rk > R:
                                return False
                        else:
                            cosd = (R * R + D * D - Rk * Rk) / (2.0 * R * D)
                            if cosd <= -1.0:
                                return False
                            if cosd < 1.0:
                                if na + 2 > 512:
                                    return True  # too crowded to tell: stay active
                                phi = math.atan2(dy, dx)
                                delta = math.acos(cosd)
                                angles[na] = phi - delta
                                angles[na + 1] = phi + delta
                                na += 2
                k = st.next_all[k]
    for u in range(8):
        angles[na] = 2.0 * math.pi * u / 8.0 + 0.1
        na += 1
    need_inside = st.kind[i] != 0
    for q in range(na):
        px = xi + R * math.cos(angles[q])
        py = yi + R * math.sin(angles[q])
        if _is_valid(px, py, p.r_probe, need_inside, st, w, g, p):
            return True
    return False


@njit(cache=True)
def _insert_all(i, st, g):
    cx, cy = _cell(st.x[i, 0], st.x[i, 1], g)
    c = cx * g.ny + cy
    st.next_all[i] = st.head_all[c]
    st.head_all[c] = i


@njit(cache=True)
def _insert_active(i, st, g):
    cx, cy = _cell(st.x[i, 0], st.x[i, 1], g)
    c = cx * g.ny + cy
    h = st.head_act[c]
    st.anext[i] = h
    st.aprev[i] = -1
    if h != -1:
        st.aprev[h] = i
    st.head_act[c] = i
    st.active[i] = True
    h = st.rhead[cy]
    st.rnext[i] = h
    st.rprev[i] = -1
    if h != -1:
        st.rprev[h] = i
    st.rhead[cy] = i
    m = st.counters[4]
    st.act_list[m] = i
    st.act_pos[i] = m
    st.counters[4] = m + 1


@njit(cache=True)
def _remove_active(i, st, g):
    cx, cy = _cell(st.x[i, 0], st.x[i, 1], g)
    c = cx * g.ny + cy
    a, b = st.aprev[i], st.anext[i]
    if a != -1:
        st.anext[a] = b
    else:
        st.head_act[c] = b
    if b != -1:
        st.aprev[b] = a
    st.active[i] = False
    a, b = st.rprev[i], st.rnext[i]
    if a != -1:
        st.rnext[a] = b
    else:
        st.rhead[cy] = b
    if b != -1:
        st.rprev[b] = a
    m = st.counters[4] - 1
    last = st.act_list[m]
    st.act_list[st.act_pos[i]] = last
    st.act_pos[last] = st.act_pos[i]
    st.counters[4] = m
