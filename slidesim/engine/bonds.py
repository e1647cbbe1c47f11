"""Cemented bonds: creation below δ_cre and irreversible rupture (SPEC §3, thesis 2.6.2).

A bond remembers the material point where its two bodies touched when it was created (the
midpoint of the gap), once in the frame of each body. It breaks when the two copies of that
point separate so that one leaves the ellipse of semi-axes ε_n ℓ (normal) and ε_t ℓ (tangential)
around the other (fig. 2.17): (δ_n / ε_n ℓ)² + (δ_t / ε_t ℓ)² > 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine.detect import disk_segment_gap
from slidesim.state import DISK_DISK


@njit(cache=True)
def _rotate(ax, ay, angle):
    c = np.cos(angle)
    s = np.sin(angle)
    return c * ax - s * ay, s * ax + c * ay


@njit(cache=True)
def bond_anchors(x, theta_rot, r, seg_a, i, j, kind, normal, gap, shift):
    """Body-frame anchors of new bonds at the midpoint of the gap of each pair.

    Returns (anchor_i, anchor_j): (b, 2) each; anchor_j is relative to end a of the segment for
    a disk–line bond (lines translate only).
    """
    nb = i.shape[0]
    anchor_i = np.empty((nb, 2))
    anchor_j = np.empty((nb, 2))
    for k in range(nb):
        a = i[k]
        nx = normal[k, 0]
        ny = normal[k, 1]
        reach = r[a] + 0.5 * gap[k]
        px = x[a, 0] - reach * nx
        py = x[a, 1] - reach * ny
        anchor_i[k, 0], anchor_i[k, 1] = _rotate(px - x[a, 0], py - x[a, 1], -theta_rot[a])
        b = j[k]
        if kind[k] == DISK_DISK:
            bx = x[b, 0] + shift[k]
            anchor_j[k, 0], anchor_j[k, 1] = _rotate(px - bx, py - x[b, 1], -theta_rot[b])
        else:  # the periodic image of the disk that touches the segment
            anchor_j[k, 0] = px + shift[k] - seg_a[b, 0]
            anchor_j[k, 1] = py - seg_a[b, 1]
    return anchor_i, anchor_j


@njit(cache=True)
def squared_rupture_fraction(x, theta_rot, r, seg_a, seg_b, i, j, kind, anchor_i, anchor_j,
                             length, eps_n, eps_t, periodic, period):
    """(b,) how far each bond's two material points have separated, in units of the rupture
    ellipse (fig. 2.17), squared: (δ_n / ε_n ℓ)² + (δ_t / ε_t ℓ)²; 0 where they coincide, 1 on
    the ellipse (the bond breaks beyond it), inf for two coincident centres."""
    nb = i.shape[0]
    fraction = np.zeros(nb)
    for k in range(nb):
        a = i[k]
        b = j[k]
        ox, oy = _rotate(anchor_i[k, 0], anchor_i[k, 1], theta_rot[a])
        pix = x[a, 0] + ox
        piy = x[a, 1] + oy
        if kind[k] == DISK_DISK:
            ox, oy = _rotate(anchor_j[k, 0], anchor_j[k, 1], theta_rot[b])
            pjx = x[b, 0] + ox
            pjy = x[b, 1] + oy
            dx = x[a, 0] - x[b, 0]
            dy = x[a, 1] - x[b, 1]
            if periodic:
                image = period * np.floor(dx / period + 0.5)
                dx -= image
                pjx += image
        else:
            pjx = seg_a[b, 0] + anchor_j[k, 0]
            pjy = seg_a[b, 1] + anchor_j[k, 1]
            if periodic:  # the image of the disk nearest the line's anchor
                image = -period * np.floor((pix - pjx) / period + 0.5)
                pix += image
            _, dx, dy, _ = disk_segment_gap(x[a, 0], x[a, 1], r[a], seg_a[b, 0], seg_a[b, 1],
                                            seg_b[b, 0], seg_b[b, 1], periodic, period)
        dist = np.sqrt(dx * dx + dy * dy)
        if dist == 0.0:
            fraction[k] = np.inf
            continue
        nx = dx / dist
        ny = dy / dist
        sx = pix - pjx
        sy = piy - pjy
        dn = sx * nx + sy * ny
        dt_ = sx * ny - sy * nx
        en = eps_n[k] * length[k]
        et = eps_t[k] * length[k]
        fraction[k] = (dn / en) ** 2 + (dt_ / et) ** 2
    return fraction


@njit(cache=True)
def broken_bonds(x, theta_rot, r, seg_a, seg_b, i, j, kind, anchor_i, anchor_j, length,
                 eps_n, eps_t, periodic, period):
    """Boolean (b,) mask of the bonds whose material points have left the rupture ellipse."""
    return squared_rupture_fraction(x, theta_rot, r, seg_a, seg_b, i, j, kind, anchor_i,
                                    anchor_j, length, eps_n, eps_t, periodic, period) > 1.0
