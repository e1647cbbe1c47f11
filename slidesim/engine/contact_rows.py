"""The Gauss–Seidel sweeps' working layout: one row of floats per contact and one per disk.

A sweep visits the contacts in order and, for each, reads about fifteen numbers of the contact
and six of each of its two disks. Kept as fifteen and five separate arrays (the layout of
:class:`slidesim.engine.nlgs.LocalProblems` and :class:`~slidesim.engine.nlgs.Bodies`), that is
twenty memory streams and ten scattered cache lines per contact; as rows, the contact is two
cache lines read in sequence and each disk one line (1.2–1.3× on the 16 000-disk pile, measured
with ``benchmarks/bench_sweep.py``). The row holds the effective masses and their inverses: the
local solutions multiply by m_n, m_t, m_r instead of dividing by 1/m (a division sits on the
chain from one contact's update to the next), the measures multiply by the inverses. ℓ and ℓ/m_r
(only the measures of a rolling contact read them) are a second, narrow row.

:func:`pack` copies the step's local problems and the (warm-started) velocities into rows once a
step; :func:`unpack` writes the impulses and velocities back. The line bodies' arrays are not
copied: the sweeps update ``line_v`` in place.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

# contact row: the local problem of eqs. 2.33–2.35, 2.40–2.42, 2.61–2.67, 2.70
NX, NY = 0, 1
"""Contact normal n (unit; t = (n_y, −n_x))."""
IMP_N, IMP_T, IMP_S = 2, 3, 4
"""Impulses N, T (N·s) and the rolling impulse S (N·m·s): warm start in, solution out."""
MU_S, ROLL_BOUND, TENSILE = 5, 6, 7
"""μ_s, μ_r ℓ (m; 0: no rolling friction) and N_a = f_a Δt (N·s; 0 if not bonded)."""
U_MIN, UT_TARGET, W_TARGET = 8, 9, 10
"""Lower bound of ū_n (m/s), −ρ_t u_t⁻ (m/s), −ρ_w ω⁻ (rad/s)."""
M_N, M_T, M_R = 11, 12, 13
"""Effective masses m_n, m_t (kg) and m_r (kg m²): the local solutions multiply by them."""
INV_MN, INV_MT = 14, 15
"""1/m_n, 1/m_t (1/kg): a correction's change of relative velocity, for the measures."""
CONTACT_WIDTH = 16
"""Floats per contact row: two 64-byte cache lines."""

# rolling row: read by the measures of contacts with rolling friction only
ROLL_LENGTH, ROLL_INV_MR = 0, 1
"""ℓ (m) and ℓ/m_r (1/(kg m)): the rolling impulse's share of the measures."""
ROLLING_WIDTH = 2

# body row
VX, VY, OMEGA, INV_MASS, INV_INERTIA, RADIUS = 0, 1, 2, 3, 4, 5
"""Velocity (m/s), spin (rad/s), 1/m (1/kg), 1/I (1/(kg m²)), radius (m)."""
BODY_WIDTH = 8
"""Floats per disk row: 6 used, padded to one 64-byte cache line."""


class Rows(NamedTuple):
    """The sweeps' state of one step (see the module doc)."""

    ij: np.ndarray  # (c, 2) int64: the contact's disk, and its second disk or segment
    disk_pair: np.ndarray  # (c,) bool: disk–disk (else disk–segment)
    contact: np.ndarray  # (c, CONTACT_WIDTH) float64
    rolling: np.ndarray  # (c, ROLLING_WIDTH) float64
    body: np.ndarray  # (n, BODY_WIDTH) float64
    line_v: np.ndarray  # (nb, 2) m/s, the Bodies' own array (updated in place)
    line_inv_mass: np.ndarray  # (nb, 2) 1/kg, 0 on imposed axes
    seg_body: np.ndarray  # (ns,) int32


@njit(cache=True)
def _fill(p, b, ij, disk_pair, contact, rolling, body, disk_disk):
    for c in range(p.i.shape[0]):
        ij[c, 0] = p.i[c]
        ij[c, 1] = p.j[c]
        disk_pair[c] = p.kind[c] == disk_disk
        row = contact[c]
        row[NX] = p.normal[c, 0]
        row[NY] = p.normal[c, 1]
        row[IMP_N] = p.impulse[c, 0]
        row[IMP_T] = p.impulse[c, 1]
        row[IMP_S] = p.impulse[c, 2]
        row[MU_S] = p.mu_s[c]
        row[ROLL_BOUND] = p.mu_r[c] * p.roll_length[c]
        row[TENSILE] = p.tensile[c]
        row[U_MIN] = p.u_min[c]
        row[UT_TARGET] = p.ut_target[c]
        row[W_TARGET] = p.w_target[c]
        row[M_N] = 1.0 / p.inv_mn[c]
        row[M_T] = 1.0 / p.inv_mt[c]
        row[M_R] = 1.0 / p.inv_mr[c]
        row[INV_MN] = p.inv_mn[c]
        row[INV_MT] = p.inv_mt[c]
        rolling[c, ROLL_LENGTH] = p.roll_length[c]
        rolling[c, ROLL_INV_MR] = p.roll_length[c] * p.inv_mr[c]
    for d in range(b.r.shape[0]):
        row = body[d]
        row[VX] = b.v[d, 0]
        row[VY] = b.v[d, 1]
        row[OMEGA] = b.omega[d]
        row[INV_MASS] = b.inv_mass[d]
        row[INV_INERTIA] = b.inv_inertia[d]
        row[RADIUS] = b.r[d]


@njit(cache=True)
def pack(p, b, disk_disk):
    """Rows of the local problems ``p`` and bodies ``b`` (``disk_disk``: the kind code of a
    disk–disk contact)."""
    nc = p.i.shape[0]
    ij = np.empty((nc, 2), np.int64)
    disk_pair = np.empty(nc, np.bool_)
    contact = np.zeros((nc, CONTACT_WIDTH))
    rolling = np.zeros((nc, ROLLING_WIDTH))
    body = np.zeros((b.r.shape[0], BODY_WIDTH))
    _fill(p, b, ij, disk_pair, contact, rolling, body, disk_disk)
    return Rows(ij, disk_pair, contact, rolling, body, b.line_v, b.line_inv_mass, b.seg_body)


@njit(cache=True)
def unpack(rows, p, b):
    """Write the rows' impulses into ``p.impulse`` and their velocities into ``b.v``,
    ``b.omega``."""
    contact = rows.contact
    for c in range(contact.shape[0]):
        p.impulse[c, 0] = contact[c, IMP_N]
        p.impulse[c, 1] = contact[c, IMP_T]
        p.impulse[c, 2] = contact[c, IMP_S]
    body = rows.body
    for d in range(body.shape[0]):
        b.v[d, 0] = body[d, VX]
        b.v[d, 1] = body[d, VY]
        b.omega[d] = body[d, OMEGA]
