"""Anderson-accelerated Gauss–Seidel: the sweeps of :mod:`slidesim.engine.nlgs`, extrapolated.

A Gauss–Seidel sweep is a fixed-point map r ↦ G(r) on the impulses of the active contacts; it
solves every local law exactly (SPEC §3: eqs. 2.40–2.42, 2.64–2.67, 2.70) but carries a
correction only about one contact further per sweep, so the slow, smooth error modes of a tall
force chain decay in O(n²) sweeps. Anderson acceleration (type II, Walker & Ni, SIAM J. Numer.
Anal. 49 (2011); for contact, Peng et al., ACM TOG 37 (2018)) combines the last ``m`` sweeps:

    r_{k+1} = G(r_k) − ΔG γ,   γ = argmin ‖f_k − ΔF γ‖,   f_k = G(r_k) − r_k,

with ΔF, ΔG the differences of the last residuals and images. On a linear problem this is a
GMRES in disguise. The extrapolated impulses are projected back on the laws' bounds (N ≥ −N_a,
|T| ≤ μ_s (N + N_a), |S| ≤ μ_r ℓ (N + N_a)) and the velocities are rebuilt from them, so the
next sweep starts from a consistent state; the next sweep's local solutions decide, as in plain
Gauss–Seidel. The norm is the velocity one (impulses scaled by √(1/m) of each direction).
A step whose residual grows past ``RESTART_GROWTH`` times the best one clears the history.

Cost: a sweep, one impulse-to-velocity product and ``m`` dot products per iteration. The stopping
rule and the statistics are those of the sweeps.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine.contact_rows import IMP_N, OMEGA, VX, VY, pack, unpack
from slidesim.engine.delassus import incidence, scatter
from slidesim.engine.gauss_seidel import converged_after, measured_sweep, sweep_groups
from slidesim.state import DISK_DISK

DEPTH = 5
"""m, the sweeps combined by one extrapolation."""
RESTART_GROWTH = 10.0
"""Clear the history when ‖f‖ exceeds this multiple of the smallest ‖f‖ since the last clear."""
STALL_SWEEPS = 200
"""Plain sweeps for the rest of the step once the measure has not reached a new low for this
many sweeps (near the solution a flickering active set can stall the extrapolation)."""


@njit(cache=True)
def _flat(contact, slots, scale, out):
    """The scaled impulses (N, T, S) of the contact rows ``slots`` into ``out``."""
    for s in range(slots.shape[0]):
        c = slots[s]
        for k in range(3):
            out[3 * s + k] = contact[c, IMP_N + k] * scale[3 * s + k]


@njit(cache=True)
def _project_and_store(x, slots, scale, p, contact, imp):
    """Impulses from the scaled x, projected on the laws' bounds, into the contact rows and
    imp."""
    for s in range(slots.shape[0]):
        c = slots[s]
        na = p.tensile[c]
        n_ = max(x[3 * s] / scale[3 * s], -na)
        bound = n_ + na
        t_max = p.mu_s[c] * bound
        s_max = p.mu_r[c] * p.roll_length[c] * bound
        t_ = min(max(x[3 * s + 1] / scale[3 * s + 1], -t_max), t_max)
        r_ = min(max(x[3 * s + 2] / scale[3 * s + 2], -s_max), s_max)
        contact[c, IMP_N] = n_
        contact[c, IMP_N + 1] = t_
        contact[c, IMP_N + 2] = r_
        imp[s, 0] = n_
        imp[s, 1] = t_
        imp[s, 2] = r_


@njit(cache=True)
def solve(p, b, params, grouping, domain):
    """Anderson-accelerated sweeps (in the order ``grouping``, as in
    :func:`slidesim.engine.gauss_seidel.solve`) until the sweep's
    measure < tolerance or max_sweeps; as :func:`slidesim.engine.gauss_seidel.solve` (velocities
    warm-started on entry, v⁺ on return). Returns (sweeps, final measure, converged)."""
    slots = np.flatnonzero(p.active)
    m = slots.shape[0]
    if m == 0:
        return 0, 0.0, True
    n_disks = b.v.shape[0]
    n_lines = b.line_v.shape[0]
    # v_free = v − M⁻¹ H r₀ is rebuilt below from the warm-started velocities
    ptr, ent = incidence(p.i, p.j, p.kind, b.seg_body, slots, n_disks, n_lines)
    imp = np.empty((m, 3))
    for s in range(m):
        for k in range(3):
            imp[s, k] = p.impulse[slots[s], k]
    dv = np.zeros((n_disks, 2))
    dw = np.zeros(n_disks)
    dlv = np.zeros((n_lines, 2))
    scatter(imp, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.inv_mass, b.inv_inertia,
             b.r, b.line_inv_mass, ptr, ent, dv, dw, dlv)
    v_free = b.v - dv
    w_free = b.omega - dw
    lv_free = b.line_v - dlv
    size = 3 * m
    scale = np.empty(size)
    for s in range(m):
        c = slots[s]
        scale[3 * s] = np.sqrt(p.inv_mn[c])
        scale[3 * s + 1] = np.sqrt(p.inv_mt[c])
        scale[3 * s + 2] = np.sqrt(p.inv_mr[c])
    groups = sweep_groups(p, b, grouping, domain)
    rows = pack(p, b, DISK_DISK)
    x = np.empty(size)
    xg = np.empty(size)
    f = np.empty(size)
    f_prev = np.zeros(size)
    xg_prev = np.zeros(size)
    d_f = np.zeros((DEPTH, size))  # rows: contiguous passes
    d_g = np.zeros((DEPTH, size))
    gram = np.zeros((DEPTH, DEPTH))
    rhs = np.zeros(DEPTH)
    count = 0
    head = 0
    best = np.inf
    best_measure = np.inf
    since_best = 0
    accelerate = True
    _flat(rows.contact, slots, scale, x)
    sweeps = 0
    measure = 0.0
    converged = False
    previous_sum_n = 0.0
    while sweeps < params.max_sweeps:
        measure, previous_sum_n = measured_sweep(groups, rows, params, sweeps, previous_sum_n)
        sweeps += 1
        if np.isnan(measure):
            break
        if converged_after(params, sweeps, measure):
            converged = True
            break
        if measure < best_measure:
            best_measure = measure
            since_best = 0
        else:
            since_best += 1
        if since_best > STALL_SWEEPS:
            accelerate = False  # stalled (the active set flickers): plain sweeps from here
        if not accelerate:
            continue
        _flat(rows.contact, slots, scale, xg)
        norm = 0.0
        for q in range(size):
            f[q] = xg[q] - x[q]
            norm += f[q] * f[q]
        norm = np.sqrt(norm)
        if norm > RESTART_GROWTH * best:
            count = 0  # the history misleads: restart it
            head = 0
            best = norm
        elif norm < best:
            best = norm
        if sweeps > 1:
            col = head
            for q in range(size):
                d_f[col, q] = f[q] - f_prev[q]
                d_g[col, q] = xg[q] - xg_prev[q]
            head = (head + 1) % DEPTH
            count = min(count + 1, DEPTH)
            for a in range(count):  # the Gram matrix of ΔF, one new column a step
                acc = 0.0
                for q in range(size):
                    acc += d_f[a, q] * d_f[col, q]
                gram[a, col] = acc
                gram[col, a] = acc
        for q in range(size):
            f_prev[q] = f[q]
            xg_prev[q] = xg[q]
        if count == 0:
            for q in range(size):
                x[q] = xg[q]
            continue
        # γ = argmin ‖f − ΔF γ‖ by the normal equations of the (small) history, regularised
        trace = 0.0
        for a in range(count):
            acc = 0.0
            for q in range(size):
                acc += d_f[a, q] * f[q]
            rhs[a] = acc
            trace += gram[a, a]
        system = gram[:count, :count].copy()
        for a in range(count):
            system[a, a] += 1e-10 * trace + 1e-300
        gamma = np.linalg.solve(system, rhs[:count])
        for q in range(size):
            x[q] = xg[q]
        for a in range(count):
            ga = gamma[a]
            for q in range(size):
                x[q] -= d_g[a, q] * ga
        _project_and_store(x, slots, scale, p, rows.contact, imp)
        _flat(rows.contact, slots, scale, x)  # the projected point is where the next sweep starts
        scatter(imp, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.inv_mass,
                 b.inv_inertia, b.r, b.line_inv_mass, ptr, ent, dv, dw, dlv)
        body = rows.body
        for d in range(n_disks):
            body[d, VX] = v_free[d, 0] + dv[d, 0]
            body[d, VY] = v_free[d, 1] + dv[d, 1]
            body[d, OMEGA] = w_free[d] + dw[d]
        for line in range(n_lines):
            b.line_v[line, 0] = lv_free[line, 0] + dlv[line, 0]
            b.line_v[line, 1] = lv_free[line, 1] + dlv[line, 1]
    unpack(rows, p, b)
    return sweeps, measure, converged
