"""The Delassus operator W = Hᵀ M⁻¹ H of the active contacts, as matrix-free kernels.

H maps contact impulses r = (N, T, S) to body impulses (eqs. 2.17–2.27 transposed), M⁻¹ gives
body velocities, Hᵀ the relative velocities (u_n, u_t, ω_rel) back: W r is the change of the
contacts' relative velocities that the impulses r cause (1/kg). Used by the projected conjugate
gradient (:mod:`slidesim.engine.mprgp`) and to rebuild velocities from extrapolated impulses
(:mod:`slidesim.engine.anderson`).

Both halves run over the cores with ``prange`` and sum in a fixed order (each body over its
incidence list; dot products in fixed blocks), so the results are the same bits for any number
of threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from slidesim.state import DISK_DISK

BLOCK = 2048
"""Entries per partial sum of a dot product: fixed blocks keep sums thread-count independent."""


@njit(cache=True)
def active_slots(active):
    return np.flatnonzero(active).astype(np.int64)


@njit(cache=True)
def incidence(i, j, kind, seg_body, slots, n_disks, n_lines):
    """Body-to-contact incidence (CSR): for body b (disks, then lines) the entries
    ent[ptr[b]:ptr[b+1]] = 2·slot + side, side 0 for the contact's first body, 1 its second."""
    n_bodies = n_disks + n_lines
    count = np.zeros(n_bodies + 1, np.int64)
    for s in range(slots.shape[0]):
        c = slots[s]
        count[i[c] + 1] += 1
        if kind[c] == DISK_DISK:
            count[j[c] + 1] += 1
        else:
            count[n_disks + seg_body[j[c]] + 1] += 1
    ptr = np.cumsum(count)
    fill = ptr[:-1].copy()
    ent = np.empty(ptr[-1], np.int64)
    for s in range(slots.shape[0]):
        c = slots[s]
        ent[fill[i[c]]] = 2 * s
        fill[i[c]] += 1
        second = j[c] if kind[c] == DISK_DISK else n_disks + seg_body[j[c]]
        ent[fill[second]] = 2 * s + 1
        fill[second] += 1
    return ptr, ent


@njit(cache=True, parallel=True)
def scatter(imp, slots, i, j, kind, normal, seg_body, inv_mass, inv_inertia, r, line_inv_mass,
             ptr, ent, dv, dw, dlv):
    """Body velocities of the contact impulses imp (m, 3): dv = M⁻¹ H imp (the sums of
    2.17–2.27's transposes), per body over its incidence list (parallel, fixed order)."""
    n_disks = dv.shape[0]
    n_bodies = ptr.shape[0] - 1
    for b in prange(n_bodies):
        px = 0.0
        py = 0.0
        mom = 0.0
        for e in range(ptr[b], ptr[b + 1]):
            s = ent[e] >> 1
            side = ent[e] & 1
            c = slots[s]
            nx = normal[c, 0]
            ny = normal[c, 1]
            n_ = imp[s, 0]
            t_ = imp[s, 1]
            fx = n_ * nx + t_ * ny
            fy = n_ * ny - t_ * nx
            if side == 0:
                px += fx
                py += fy
                mom += r[b] * t_ + imp[s, 2]
            else:
                px -= fx
                py -= fy
                if b < n_disks:
                    mom += r[b] * t_ - imp[s, 2]
        if b < n_disks:
            dv[b, 0] = inv_mass[b] * px
            dv[b, 1] = inv_mass[b] * py
            dw[b] = inv_inertia[b] * mom
        else:
            line = b - n_disks
            dlv[line, 0] = line_inv_mass[line, 0] * px
            dlv[line, 1] = line_inv_mass[line, 1] * py


@njit(cache=True, parallel=True)
def gather(v, w, lv, slots, i, j, kind, normal, seg_body, r, out):
    """Relative velocities (u_n, u_t, ω_rel) of the contacts (2.17–2.27), t = (n_y, −n_x)."""
    for s in prange(slots.shape[0]):
        c = slots[s]
        a = i[c]
        o = j[c]
        nx = normal[c, 0]
        ny = normal[c, 1]
        if kind[c] == DISK_DISK:
            dvx = v[a, 0] - v[o, 0]
            dvy = v[a, 1] - v[o, 1]
            spin = w[a] * r[a] + w[o] * r[o]
            rel = w[a] - w[o]
        else:
            body = seg_body[o]
            dvx = v[a, 0] - lv[body, 0]
            dvy = v[a, 1] - lv[body, 1]
            spin = w[a] * r[a]
            rel = w[a]
        out[s, 0] = dvx * nx + dvy * ny
        out[s, 1] = dvx * ny - dvy * nx + spin
        out[s, 2] = rel


@njit(cache=True, parallel=True)
def dot(a, b):
    """Σ a·b over flat arrays, in fixed blocks (the same sum for any thread count)."""
    n = a.shape[0]
    nblk = (n + BLOCK - 1) // BLOCK
    part = np.zeros(nblk)
    for k in prange(nblk):
        acc = 0.0
        for q in range(k * BLOCK, min(n, (k + 1) * BLOCK)):
            acc += a[q] * b[q]
        part[k] = acc
    total = 0.0
    for k in range(nblk):
        total += part[k]
    return total


@njit(cache=True)
def apply_scaled(x, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, out):
    """out = A x = S W S x (flat, 3m), S = diag(sc); dv, dw, dlv, u are work arrays."""
    m = slots.shape[0]
    imp = u  # reuse u (m, 3) as the impulse buffer, then as the velocity buffer
    for s in range(m):
        for k in range(3):
            imp[s, k] = x[3 * s + k] * sc[3 * s + k]
    scatter(imp, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.inv_mass, b.inv_inertia, b.r,
             b.line_inv_mass, ptr, ent, dv, dw, dlv)
    gather(dv, dw, dlv, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.r, u)
    for s in range(m):
        for k in range(3):
            out[3 * s + k] = u[s, k] * sc[3 * s + k]
