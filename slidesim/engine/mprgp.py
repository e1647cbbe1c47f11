"""Projected conjugate gradient (MPRGP) for the contact impulses, on both cores.

The same local laws as :mod:`slidesim.engine.nlgs` (Signorini with the bond's tensile bound,
Coulomb, rolling friction; SPEC §3, eqs. 2.40–2.42, 2.64–2.67, 2.70), solved globally instead
of one contact at a time. With the friction thresholds frozen, the step's contact problem is a
bound-constrained quadratic programme in the impulses r = (N, T, S) of the active contacts:

    minimise  ½ rᵀ W r − rᵀ (u* − u_free)   subject to   lo ≤ r ≤ hi,

with W = Hᵀ M⁻¹ H the Delassus operator (relative velocity per unit impulse, 1/kg), u_free
the relative velocities of the free motion, u* the targets (u_min, −ρ_t u_t⁻, −ρ_w ω⁻) and the
bounds N ≥ −N_a, |T| ≤ μ_s (N + N_a), |S| ≤ μ_r ℓ (N + N_a). Its gradient is g = u − u*, the
relative velocity's distance to its target (m/s), and its KKT conditions are exactly the local
laws. The thresholds μ (N + N_a) are updated from N between solves (the fixed point on the
Tresca thresholds of Renouf & Alart, CMAME 194 (2005), which gives the non-associated Coulomb
law, not the convexified cone of APGD).

The inner solver is Dostál's MPRGP (modified proportioning with reduced gradient projections,
Dostál & Schöberl, Comput. Optim. Appl. 30 (2005)): conjugate gradient steps on the free set,
expansion steps that add bounds, proportioning steps that release them. The variables are
scaled by the diagonal of W (Jacobi preconditioning that keeps the bounds a box). A Gauss–Seidel
sweep carries a correction about one contact further per sweep; conjugate gradients carry it
over the whole force chain in about √κ iterations.

Cost unit: one product W p (:mod:`slidesim.engine.delassus`: an impulse-to-velocity scatter
over bodies, a velocity-to-contact gather over contacts), about one Gauss–Seidel sweep, on all
cores and the same bits for any thread count.

Stopping rule: the natural-map residual max |r − P(r − g)| over the contacts, in m/s (how far
any relative velocity is from what its law allows, with the thresholds of the current N), below
the tolerance; each frozen-threshold solve stops on its projected gradient.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine.delassus import (active_slots, apply_scaled, dot, gather, incidence,
                                      scatter)

GAMMA = 1.0
"""Proportioning constant Γ of MPRGP (Dostál recommends 1)."""
INNER_FRACTION = 0.1
"""Each frozen-threshold solve stops at this fraction of the residual it started from (or at
the tolerance): the thresholds μ(N + N_a) it freezes are only that accurate."""
NORM_ITERATIONS = 8
"""Power iterations estimating ‖A‖ for the expansion step length ᾱ = 1.9/‖A‖."""


@njit(cache=True)
def _split(y, g, lo, hi, alpha_bar, phi, beta):
    """Free gradient φ, chopped gradient β; returns (βᵀβ, φ̃ᵀφ) with φ̃ the reduced free
    gradient of the box (Dostál's proportioning test)."""
    beta_sq = 0.0
    phit_phi = 0.0
    for q in range(y.shape[0]):
        if hi[q] <= lo[q]:  # a fixed variable (zero threshold)
            phi[q] = 0.0
            beta[q] = 0.0
        elif y[q] <= lo[q]:
            phi[q] = 0.0
            beta[q] = min(g[q], 0.0)
        elif y[q] >= hi[q]:
            phi[q] = 0.0
            beta[q] = max(g[q], 0.0)
        else:
            phi[q] = g[q]
            beta[q] = 0.0
            if g[q] > 0.0:
                phit_phi += min((y[q] - lo[q]) / alpha_bar, g[q]) * g[q]
            else:
                phit_phi += max((y[q] - hi[q]) / alpha_bar, g[q]) * g[q]
        beta_sq += beta[q] * beta[q]
    return beta_sq, phit_phi


@njit(cache=True)
def _velocity_residual(phi, beta, sc):
    """max |φ + β| in m/s: the scaled projected gradient back in velocity units (g_r = g_y/sc)."""
    worst = 0.0
    for q in range(phi.shape[0]):
        val = abs(phi[q] + beta[q]) / sc[q]
        if val > worst:
            worst = val
    return worst


@njit(cache=True)
def _max_step(y, d, lo, hi):
    """Largest α ≥ 0 with lo ≤ y − α d ≤ hi."""
    step = np.inf
    for q in range(y.shape[0]):
        if d[q] > 0.0:
            cand = (y[q] - lo[q]) / d[q]
        elif d[q] < 0.0:
            cand = (y[q] - hi[q]) / d[q]
        else:
            continue
        if cand < step:
            step = cand
    return max(step, 0.0)


@njit(cache=True)
def _project(y, lo, hi):
    for q in range(y.shape[0]):
        if y[q] < lo[q]:
            y[q] = lo[q]
        elif y[q] > hi[q]:
            y[q] = hi[q]


@njit(cache=True)
def _bounds(y, sc, slots, p, lo, hi):
    """Box of the frozen-threshold problem from the current N (in scaled units, y = r/sc):
    N ≥ −N_a, |T| ≤ μ_s (N + N_a), |S| ≤ μ_r ℓ (N + N_a)."""
    for s in range(slots.shape[0]):
        c = slots[s]
        na = p.tensile[c]
        n_ = y[3 * s] * sc[3 * s]
        lo[3 * s] = -na / sc[3 * s]
        hi[3 * s] = np.inf
        bound = max(n_ + na, 0.0)
        t_max = p.mu_s[c] * bound / sc[3 * s + 1]
        s_max = p.mu_r[c] * p.roll_length[c] * bound / sc[3 * s + 2]
        lo[3 * s + 1] = -t_max
        hi[3 * s + 1] = t_max
        lo[3 * s + 2] = -s_max
        hi[3 * s + 2] = s_max


@njit(cache=True)
def _gradient(y, rhs, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, g):
    apply_scaled(y, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, g)
    for q in range(g.shape[0]):
        g[q] -= rhs[q]


@njit(cache=True)
def _norm_estimate(sc, slots, p, b, ptr, ent, dv, dw, dlv, u, n_iter):
    """Power iterations on A from a fixed start: ≈ ‖A‖ (a lower estimate, hence the margin
    the caller applies)."""
    size = 3 * slots.shape[0]
    x = np.empty(size)
    for q in range(size):
        x[q] = 1.0 + 0.5 * ((q * 7919) % 13) / 13.0
    ax = np.empty(size)
    lam = 1.0
    for _ in range(n_iter):
        nrm = np.sqrt(dot(x, x))
        if nrm == 0.0:
            break
        for q in range(size):
            x[q] /= nrm
        apply_scaled(x, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, ax)
        lam = np.sqrt(dot(ax, ax))
        x, ax = ax, x
    return max(lam, 1.0)


@njit(cache=True)
def solve(p, b, tolerance, max_iterations):
    """MPRGP with friction-threshold updates; p, b as in :func:`slidesim.engine.gauss_seidel.solve`.

    On entry b.v, b.omega, b.line_v are the free velocities and p.impulse the warm start
    (zero on inactive contacts); on return the velocities are v⁺ and p.impulse the solution.
    Returns (products W p done, largest velocity residual in m/s, converged).
    """
    slots = active_slots(p.active)
    m = slots.shape[0]
    n_disks = b.v.shape[0]
    n_lines = b.line_v.shape[0]
    if m == 0:
        return 0, 0.0, True
    ptr, ent = incidence(p.i, p.j, p.kind, b.seg_body, slots, n_disks, n_lines)
    dv = np.zeros((n_disks, 2))
    dw = np.zeros(n_disks)
    dlv = np.zeros((n_lines, 2))
    u = np.empty((m, 3))
    size = 3 * m
    sc = np.empty(size)   # 1/√diag(W): r = sc·y
    y = np.empty(size)
    rhs = np.empty(size)
    for s in range(m):
        c = slots[s]
        sc[3 * s] = 1.0 / np.sqrt(p.inv_mn[c])
        sc[3 * s + 1] = 1.0 / np.sqrt(p.inv_mt[c])
        sc[3 * s + 2] = 1.0 / np.sqrt(p.inv_mr[c])
        for k in range(3):
            y[3 * s + k] = p.impulse[c, k] / sc[3 * s + k]
    # rhs = S (u* − u_free)
    gather(b.v, b.omega, b.line_v, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.r, u)
    for s in range(m):
        c = slots[s]
        rhs[3 * s] = (p.u_min[c] - u[s, 0]) * sc[3 * s]
        rhs[3 * s + 1] = (p.ut_target[c] - u[s, 1]) * sc[3 * s + 1]
        rhs[3 * s + 2] = (p.w_target[c] - u[s, 2]) * sc[3 * s + 2]
    lo = np.empty(size)
    hi = np.empty(size)
    g = np.empty(size)
    phi = np.empty(size)
    beta = np.empty(size)
    pdir = np.empty(size)
    ap = np.empty(size)
    products = 0
    alpha_bar = 0.0
    residual = np.inf
    converged = False
    while products < max_iterations:
        # outer: thresholds from the current N, then MPRGP on the frozen box
        _bounds(y, sc, slots, p, lo, hi)
        _project(y, lo, hi)
        _gradient(y, rhs, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, g)
        products += 1
        residual = _natural_residual(y, g, lo, hi, sc)
        if residual < tolerance:
            converged = True
            break
        # the frozen-threshold problem needs solving only as far as the thresholds are right
        inner_tolerance = max(tolerance, INNER_FRACTION * residual)
        if alpha_bar == 0.0:
            alpha_bar = 1.9 / (1.1 * _norm_estimate(sc, slots, p, b, ptr, ent, dv, dw, dlv, u,
                                                    NORM_ITERATIONS))
            products += NORM_ITERATIONS
        beta_sq, phit_phi = _split(y, g, lo, hi, alpha_bar, phi, beta)
        for q in range(size):
            pdir[q] = phi[q]
        while products < max_iterations:
            if _velocity_residual(phi, beta, sc) < inner_tolerance:
                break
            if beta_sq <= GAMMA * GAMMA * phit_phi:
                apply_scaled(pdir, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, ap)
                products += 1
                pap = dot(pdir, ap)
                if not pap > 0.0:
                    break
                a_cg = dot(g, pdir) / pap
                a_f = _max_step(y, pdir, lo, hi)
                if a_cg <= a_f:  # conjugate gradient step
                    for q in range(size):
                        y[q] -= a_cg * pdir[q]
                        g[q] -= a_cg * ap[q]
                    beta_sq, phit_phi = _split(y, g, lo, hi, alpha_bar, phi, beta)
                    gam = dot(phi, ap) / pap
                    for q in range(size):
                        pdir[q] = phi[q] - gam * pdir[q]
                else:  # expansion step: to the boundary, then a projected gradient step
                    for q in range(size):
                        y[q] -= a_f * pdir[q]
                        g[q] -= a_f * ap[q]
                    _project(y, lo, hi)
                    _split(y, g, lo, hi, alpha_bar, phi, beta)
                    for q in range(size):
                        y[q] -= alpha_bar * phi[q]
                    _project(y, lo, hi)
                    _gradient(y, rhs, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, g)
                    products += 1
                    beta_sq, phit_phi = _split(y, g, lo, hi, alpha_bar, phi, beta)
                    for q in range(size):
                        pdir[q] = phi[q]
            else:  # proportioning step: release bounds along the chopped gradient
                apply_scaled(beta, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, ap)
                products += 1
                bab = dot(beta, ap)
                if not bab > 0.0:
                    break
                a_p = min(dot(g, beta) / bab, _max_step(y, beta, lo, hi))
                for q in range(size):
                    y[q] -= a_p * beta[q]
                    g[q] -= a_p * ap[q]
                _project(y, lo, hi)
                beta_sq, phit_phi = _split(y, g, lo, hi, alpha_bar, phi, beta)
                for q in range(size):
                    pdir[q] = phi[q]
        if np.isnan(g[0]) or np.isnan(y[0]):
            residual = np.nan
            break
    # the solution: impulses and v⁺ = v_free + M⁻¹ H r
    for s in range(m):
        c = slots[s]
        for k in range(3):
            u[s, k] = y[3 * s + k] * sc[3 * s + k]
            p.impulse[c, k] = u[s, k]
    scatter(u, slots, p.i, p.j, p.kind, p.normal, b.seg_body, b.inv_mass, b.inv_inertia, b.r,
             b.line_inv_mass, ptr, ent, dv, dw, dlv)
    for d in range(n_disks):
        b.v[d, 0] += dv[d, 0]
        b.v[d, 1] += dv[d, 1]
        b.omega[d] += dw[d]
    for line in range(n_lines):
        b.line_v[line, 0] += dlv[line, 0]
        b.line_v[line, 1] += dlv[line, 1]
    if not converged and not np.isnan(residual):
        # the last state's true residual, with the thresholds of its own N
        _bounds(y, sc, slots, p, lo, hi)
        _gradient(y, rhs, sc, slots, p, b, ptr, ent, dv, dw, dlv, u, g)
        # y may sit outside the updated box: the natural residual measures the laws there too
        residual = _natural_residual(y, g, lo, hi, sc)
        converged = residual < tolerance
    return products, residual, converged


@njit(cache=True)
def _natural_residual(y, g, lo, hi, sc):
    """max |y − P(y − g)| / sc, m/s: the local laws' violation in velocity units."""
    worst = 0.0
    for q in range(y.shape[0]):
        z = y[q] - g[q]
        if z < lo[q]:
            z = lo[q]
        elif z > hi[q]:
            z = hi[q]
        val = abs(y[q] - z) / sc[q]
        if val > worst:
            worst = val
    return worst
