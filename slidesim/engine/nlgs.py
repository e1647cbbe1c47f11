"""Nonlinear Gauss–Seidel solver for the contact impulses (SPEC §2 "Solver", thesis 2.4.5).

Each contact's local problem is solved exactly with all the others frozen, and the two bodies'
velocities are updated at once, so a sweep costs O(contacts). The normal part is independent of
the tangential and rolling parts (a normal impulse passes through both centres); tangent and
rolling are coupled through the spins and solved by sequential scalar projections, as in the
thesis. The velocities passed in are the free velocities v_free; on return they are v⁺.

Laws (SPEC §3), in impulses over the step:
- Signorini (2.40) and the cemented bond (2.70): ū_n ≥ u_min ⊥ N ≥ −N_a, with N_a = f_a Δt
  (N_a = 0 for an unbonded contact);
- Coulomb (2.41–2.42): |T| ≤ μ_s (N + N_a), sliding ⇒ T at the bound opposing ū_t;
- rolling friction (2.64–2.67): |S| ≤ μ_r ℓ (N + N_a), rolling ⇒ S at the bound opposing w̄.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from slidesim.engine.contact_rows import (IMP_N, IMP_S, IMP_T, INV_INERTIA, INV_MASS, INV_MN,
                                          INV_MT, M_N, M_R, M_T, MU_S, NX, NY, OMEGA, RADIUS,
                                          ROLL_BOUND, ROLL_INV_MR, ROLL_LENGTH, TENSILE, U_MIN,
                                          UT_TARGET, VX, VY, W_TARGET)
from slidesim.state import DISK_DISK

MEAN_IMPULSE_CHANGE = 0
"""Convergence measure: Σ|Δr| / Σ|r| over the contacts in one sweep, with r = (N, T, S/ℓ)."""
SUM_NORMAL = 1
"""Convergence measure of the thesis (2.45): |ΣN − ΣN⁻| / |ΣN| between two sweeps."""
MAX_VELOCITY_CHANGE = 2
"""Convergence measure: the largest change of a contact's relative velocity in one sweep (m/s),
max over the contacts of |ΔN|/m_n, |ΔT|/m_t and ℓ|ΔS|/m_r; the tolerance is then in m/s."""
RMS_VELOCITY_CHANGE = 3
"""Convergence measure: the quadratic mean over the active contacts of the change of their
relative velocity in one sweep (m/s), sqrt(Σ|Δu|²/n) with |Δu| as in MAX_VELOCITY_CHANGE (the
quadratic norm of LMGC90's NLGS); a few contacts that flicker between sticking and sliding
weigh as their share of the contacts, not as the whole."""
MEASURES = {"mean_impulse_change": MEAN_IMPULSE_CHANGE, "sum_normal": SUM_NORMAL,
            "max_velocity_change": MAX_VELOCITY_CHANGE, "rms_velocity_change": RMS_VELOCITY_CHANGE}
"""Convergence measures by the name used in SolverSettings and case files."""


class Bodies(NamedTuple):
    """Body arrays seen by the solver (velocities are updated in place)."""

    v: np.ndarray  # (n, 2) m/s
    omega: np.ndarray  # (n,) rad/s
    inv_mass: np.ndarray  # (n,) 1/kg
    inv_inertia: np.ndarray  # (n,) 1/(kg m²)
    r: np.ndarray  # (n,) m
    line_v: np.ndarray  # (nb, 2) m/s
    line_inv_mass: np.ndarray  # (nb, 2) 1/kg, 0 on imposed axes
    seg_body: np.ndarray  # (ns,) int32


class LocalProblems(NamedTuple):
    """Per-contact data of the step, prepared by :func:`prepare_local_problems`."""

    i: np.ndarray  # (c,) int32
    j: np.ndarray  # (c,) int32
    kind: np.ndarray  # (c,) int8
    normal: np.ndarray  # (c, 2)
    impulse: np.ndarray  # (c, 3) N·s, N·s, N·m·s — warm start in, solution out
    mu_s: np.ndarray  # (c,)
    mu_r: np.ndarray  # (c,)
    roll_length: np.ndarray  # (c,) m, ℓ of the rolling law
    tensile: np.ndarray  # (c,) N·s, N_a = f_a Δt (0 if not bonded)
    u_min: np.ndarray  # (c,) m/s, lower bound of ū_n
    ut_target: np.ndarray  # (c,) m/s, −ρ_t u_t⁻
    w_target: np.ndarray  # (c,) rad/s, −ρ_w ω⁻
    active: np.ndarray  # (c,) bool
    inv_mn: np.ndarray  # (c,) 1/kg, 1/m_n
    inv_mt: np.ndarray  # (c,) 1/kg, 1/m_t
    inv_mr: np.ndarray  # (c,) 1/(kg m²), 1/m_r


class SolverParams(NamedTuple):
    tolerance: float
    max_sweeps: int
    min_sweeps: int
    measure: int  # one of MEASURES' values
    symmetric: bool  # alternate forward and backward sweeps
    relaxation: float  # ω of the projected over-relaxation; 1: plain Gauss–Seidel
    stall_sweeps: int = 0  # stop when a window of this many sweeps gained < 10 %; 0: never


class StepStart(NamedTuple):
    """What the local problems are prepared from besides the contacts and the free velocities:
    the velocities at the start of the step and each contact's gap, bond and restitution."""

    v: np.ndarray  # (n, 2) m/s, v⁻
    omega: np.ndarray  # (n,) rad/s, ω⁻
    line_v: np.ndarray  # (nb, 2) m/s, the line bodies' v⁻
    gap: np.ndarray  # (c,) m, signed gap at the start of the step
    bonded: np.ndarray  # (c,) bool, the contact holds an intact bond
    restitution: np.ndarray  # (c, 3) ρ_n, ρ_t, ρ_w (2.39, 2.65)


@njit(cache=True)
def _prepare(p, b, start, dt, theta):
    i, j, kind, normal, impulse = p.i, p.j, p.kind, p.normal, p.impulse
    inv_mn, inv_mt, inv_mr = p.inv_mn, p.inv_mt, p.inv_mr
    u_min, ut_target, w_target, active = p.u_min, p.ut_target, p.w_target, p.active
    v, inv_mass, inv_inertia, r = b.v, b.inv_mass, b.inv_inertia, b.r
    line_inv_mass, line_v, seg_body = b.line_inv_mass, b.line_v, b.seg_body
    v_minus, omega_minus, line_v_minus = start.v, start.omega, start.line_v
    gap, bonded, rest = start.gap, start.bonded, start.restitution
    for c in range(i.shape[0]):
        a = i[c]
        o = j[c]
        nx = normal[c, 0]
        ny = normal[c, 1]
        tx = ny
        ty = -nx
        if kind[c] == DISK_DISK:
            inv_mn[c] = inv_mass[a] + inv_mass[o]
            inv_mt[c] = (inv_mass[a] + inv_mass[o] + r[a] ** 2 * inv_inertia[a]
                         + r[o] ** 2 * inv_inertia[o])
            inv_mr[c] = inv_inertia[a] + inv_inertia[o]
            dvx = v_minus[a, 0] - v_minus[o, 0]
            dvy = v_minus[a, 1] - v_minus[o, 1]
            ut_m = dvx * tx + dvy * ty + omega_minus[a] * r[a] + omega_minus[o] * r[o]
            w_m = omega_minus[a] - omega_minus[o]
            un_free = (v[a, 0] - v[o, 0]) * nx + (v[a, 1] - v[o, 1]) * ny
        else:
            body = seg_body[o]
            imx = line_inv_mass[body, 0]
            imy = line_inv_mass[body, 1]
            inv_mn[c] = inv_mass[a] + nx * nx * imx + ny * ny * imy
            inv_mt[c] = inv_mass[a] + r[a] ** 2 * inv_inertia[a] + tx * tx * imx + ty * ty * imy
            inv_mr[c] = inv_inertia[a]
            dvx = v_minus[a, 0] - line_v_minus[body, 0]
            dvy = v_minus[a, 1] - line_v_minus[body, 1]
            ut_m = dvx * tx + dvy * ty + omega_minus[a] * r[a]
            w_m = omega_minus[a]
            un_free = (v[a, 0] - line_v[body, 0]) * nx + (v[a, 1] - line_v[body, 1]) * ny
        un_m = dvx * nx + dvy * ny
        ut_target[c] = -rest[c, 1] * ut_m
        w_target[c] = -rest[c, 2] * w_m
        if bonded[c]:
            u_min[c] = 0.0
            active[c] = True
        elif rest[c, 0] > 0.0:
            predicted = gap[c] + dt * ((1.0 - theta) * un_m + theta * un_free)
            active[c] = predicted <= 0.0
            u_min[c] = max(-rest[c, 0] * un_m, 0.0)
        else:
            gap_free = gap[c] + dt * (1.0 - theta) * un_m
            u_min[c] = -max(gap_free, 0.0) / (theta * dt)
            active[c] = True
        if not active[c]:
            impulse[c, 0] = 0.0
            impulse[c, 1] = 0.0
            impulse[c, 2] = 0.0


def prepare_local_problems(p, b, start, dt, theta):
    """Effective masses (2.33, 2.35, 2.61), targets and activity of every contact.

    ``p``: the :class:`LocalProblems` (their masses, targets and ``active`` are written);
    ``b``: the :class:`Bodies` with the free velocities; ``start``: the :class:`StepStart`
    (velocities at the start of the step, gaps, bonds, restitution ρ_n, ρ_t, ρ_w);
    ``dt`` (s), ``theta``: the θ-scheme's.

    Normal target: without restitution the end-of-step gap of the θ-scheme may close but not
    become negative, u_n⁺ ≥ −max(g + Δt(1−θ)u_n⁻, 0)/(θΔt) (an existing overlap is not pushed
    out, so no energy is injected); with restitution a contact predicted to close within the
    step is active and ū_n = u_n⁺ + ρ_n u_n⁻ ≥ 0 (2.39); a bonded contact keeps its distance,
    ū_n = 0 while N > −N_a (2.70).
    """
    _prepare(p, b, start, dt, theta)


@njit(cache=True)
def sweep_range(order, start, stop, rows, backward, relax, measure):
    """Gauss–Seidel over the contacts order[start:stop] (reversed if ``backward``) of the
    step's :class:`~slidesim.engine.contact_rows.Rows`; returns (Σ|Δr|, Σ|r|, ΣN, max |Δu|,
    Σ|Δu|²) with r = (N, T, S/ℓ) and |Δu| the change of a contact's relative velocity its
    update made (m/s); with ``measure`` = MAX_VELOCITY_CHANGE only max |Δu| (the others 0: the
    impulses are the same bits). ``order`` lists active contacts only. A serial sweep is the whole list; the coloured
    sweeps call it on blocks of one colour (:mod:`slidesim.engine.coloured_gs`).

    The local solution is written out in full in a plain loop: this is the hot loop, and
    helper functions per contact cost more than the arithmetic (the same solution as an
    inlined helper cost 2.5× here: 6.1 against 2.5 ms a sweep of 33 000 contacts, measured).
    For each contact, with the others frozen (u = current relative velocity):
      N = N_old + m_n (u_min − u_n), projected on N ≥ −N_a            (2.40, 2.70)
      T = T_old + m_t (u_t* − u_t), projected on |T| ≤ μ_s (N + N_a)   (2.41–2.42)
      S = S_old + m_r (w* − w),     projected on |S| ≤ μ_r ℓ (N + N_a) (2.66–2.67)
    With ``relax`` = ω ≠ 1 each unprojected correction is multiplied by ω before its
    projection (projected successive over-relaxation; ω = 1 is the exact local solution).
    The projections are min/max, not branches: a mispredicted branch per clipped contact cost
    1.25× a sweep on the frictional pile (measured). min/max keep a NaN correction (Python's
    max(nan, x) is nan), so a diverging solve still shows in the measure.
    T is solved after N (N passes through the centres, so it does not change u_t), S after T
    (T changes the spins, hence w).
    """
    max_only = measure == MAX_VELOCITY_CHANGE
    ij = rows.ij
    disk_pairs = rows.disk_pair
    cf = rows.contact
    rl = rows.rolling
    bd = rows.body
    line_v = rows.line_v
    line_inv_mass = rows.line_inv_mass
    seg_body = rows.seg_body
    change = 0.0
    size = 0.0
    sum_n = 0.0
    du_max = 0.0
    du_sq = 0.0
    for k in range(stop - start):
        c = order[stop - 1 - k] if backward else order[start + k]
        a = ij[c, 0]
        o = ij[c, 1]
        nx = cf[c, NX]
        ny = cf[c, NY]
        disk_pair = disk_pairs[c]
        body = seg_body[o] if not disk_pair else 0
        n_old = cf[c, IMP_N]
        t_old = cf[c, IMP_T]
        s_old = cf[c, IMP_S]
        r_a = bd[a, RADIUS]
        inv_i_a = bd[a, INV_INERTIA]
        # relative velocity (2.17–2.27), t = (n_y, −n_x)
        if disk_pair:
            dvx = bd[a, VX] - bd[o, VX]
            dvy = bd[a, VY] - bd[o, VY]
            spin = bd[a, OMEGA] * r_a + bd[o, OMEGA] * bd[o, RADIUS]
        else:
            dvx = bd[a, VX] - line_v[body, 0]
            dvy = bd[a, VY] - line_v[body, 1]
            spin = bd[a, OMEGA] * r_a
        un = dvx * nx + dvy * ny
        ut = dvx * ny - dvy * nx + spin
        tensile = cf[c, TENSILE]
        # normal
        n_new = n_old + relax * (cf[c, U_MIN] - un) * cf[c, M_N]
        n_new = max(n_new, -tensile)
        bound = n_new + tensile
        # tangential (u_t unchanged by the normal impulse)
        t_max = cf[c, MU_S] * bound
        t_new = t_old + relax * (cf[c, UT_TARGET] - ut) * cf[c, M_T]
        t_new = min(max(t_new, -t_max), t_max)
        d_t = t_new - t_old
        # rolling: the spins after the tangential update; μ_r = 0 pins S at 0 (the bound),
        # so the spins are skipped (bit-identical, 1.6× a frictional sweep)
        roll_bound = cf[c, ROLL_BOUND]
        if roll_bound > 0.0:
            if disk_pair:
                w = (bd[a, OMEGA] - bd[o, OMEGA]
                     + d_t * (r_a * inv_i_a - bd[o, RADIUS] * bd[o, INV_INERTIA]))
            else:
                w = bd[a, OMEGA] + d_t * r_a * inv_i_a
            s_max = roll_bound * bound
            s_new = s_old + relax * (cf[c, W_TARGET] - w) * cf[c, M_R]
            s_new = min(max(s_new, -s_max), s_max)
        else:
            s_new = 0.0
        d_n = n_new - n_old
        d_s = s_new - s_old
        # apply (d_n n + d_t t, moment d_s) to a and the opposite to o
        px = d_n * nx + d_t * ny
        py = d_n * ny - d_t * nx
        inv_m_a = bd[a, INV_MASS]
        bd[a, VX] += inv_m_a * px
        bd[a, VY] += inv_m_a * py
        bd[a, OMEGA] += inv_i_a * (r_a * d_t + d_s)
        if disk_pair:
            inv_m_o = bd[o, INV_MASS]
            bd[o, VX] -= inv_m_o * px
            bd[o, VY] -= inv_m_o * py
            bd[o, OMEGA] += bd[o, INV_INERTIA] * (bd[o, RADIUS] * d_t - d_s)
        else:
            line_v[body, 0] -= line_inv_mass[body, 0] * px
            line_v[body, 1] -= line_inv_mass[body, 1] * py
        cf[c, IMP_N] = n_new
        cf[c, IMP_T] = t_new
        cf[c, IMP_S] = s_new
        sum_n += n_new
        du = max(abs(d_n) * cf[c, INV_MN], abs(d_t) * cf[c, INV_MT])
        if max_only:  # the other sums are not needed: 1.06× a sweep (measured)
            if d_s != 0.0:
                du = max(du, abs(d_s) * rl[c, ROLL_INV_MR])
            du_max = max(du, du_max)
            continue
        if d_s != 0.0 or s_new != 0.0:  # the rolling terms (zero where μ_r = 0)
            ell = rl[c, ROLL_LENGTH]
            change += abs(d_n) + abs(d_t) + abs(d_s) / ell
            size += abs(n_new) + abs(t_new) + abs(s_new) / ell
            du = max(du, abs(d_s) * rl[c, ROLL_INV_MR])
        else:
            change += abs(d_n) + abs(d_t)
            size += abs(n_new) + abs(t_new)
        du_sq += du * du
        if du > du_max:
            du_max = du
    return change, size, sum_n, du_max, du_sq


@njit(cache=True)
def _warm_start(p, b):
    i, j, kind, normal, impulse, active = p.i, p.j, p.kind, p.normal, p.impulse, p.active
    v, omega, inv_mass, inv_inertia, r = b.v, b.omega, b.inv_mass, b.inv_inertia, b.r
    line_v, line_inv_mass, seg_body = b.line_v, b.line_inv_mass, b.seg_body
    for c in range(i.shape[0]):
        if not active[c]:
            continue
        a = i[c]
        o = j[c]
        nx = normal[c, 0]
        ny = normal[c, 1]
        d_n = impulse[c, 0]
        d_t = impulse[c, 1]
        d_s = impulse[c, 2]
        px = d_n * nx + d_t * ny
        py = d_n * ny - d_t * nx
        v[a, 0] += inv_mass[a] * px
        v[a, 1] += inv_mass[a] * py
        omega[a] += inv_inertia[a] * (r[a] * d_t + d_s)
        if kind[c] == DISK_DISK:
            v[o, 0] -= inv_mass[o] * px
            v[o, 1] -= inv_mass[o] * py
            omega[o] += inv_inertia[o] * (r[o] * d_t - d_s)
        else:
            body = seg_body[o]
            line_v[body, 0] -= line_inv_mass[body, 0] * px
            line_v[body, 1] -= line_inv_mass[body, 1] * py


def warm_start(p, b):
    """Apply the warm-start impulses (previous step's, matched by pair key) of the active
    contacts of ``p`` (:class:`LocalProblems`) to the velocities of ``b`` (:class:`Bodies`,
    updated in place)."""
    _warm_start(p, b)


@njit(cache=True)
def sweep_measure(measure_kind, change, size, sum_n, du_max, du_sq, n_contacts, previous_sum_n):
    """The convergence measure of a sweep from its sums over ``n_contacts`` active contacts;
    returns (measure, ΣN to keep)."""
    if measure_kind == SUM_NORMAL:
        if sum_n != 0.0:
            return abs(sum_n - previous_sum_n) / abs(sum_n), sum_n
        return (0.0 if change == 0.0 else np.inf), sum_n
    if measure_kind == MAX_VELOCITY_CHANGE:
        return du_max, sum_n
    if measure_kind == RMS_VELOCITY_CHANGE:
        return np.sqrt(du_sq / max(n_contacts, 1)), sum_n
    if size > 0.0:
        return change / size, sum_n
    return (0.0 if change == 0.0 else np.inf), sum_n
