"""Nonlinear Gauss–Seidel until converged, in contact order, by colours or by slabs (SPEC §2
"Solver").

One driver for the three orders: the serial sweep is the degenerate colouring of
:func:`~slidesim.engine.coloured_gs.serial_groups` (every contact in the serial tail), the
coloured one :func:`~slidesim.engine.coloured_gs.colour_contacts`, the slabs
:func:`~slidesim.engine.domain_gs.domain_contacts`. The local solutions are those of
:func:`slidesim.engine.nlgs.sweep_range` (eqs. 2.40–2.42, 2.64–2.67, 2.70), on the step's rows
(:mod:`slidesim.engine.contact_rows`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine import coloured_gs, domain_gs
from slidesim.engine.contact_rows import pack, unpack
from slidesim.engine.nlgs import sweep_measure
from slidesim.state import DISK_DISK

SERIAL, COLOURED, SLABS = 0, 1, 2
"""Orders of the sweeps: contact order, graph colours (:mod:`~slidesim.engine.coloured_gs`),
slabs of disks (:mod:`~slidesim.engine.domain_gs`)."""


@njit(cache=True)
def sweep_groups(p, b, grouping, domain):
    """(order, ptr, offsets, partial, grouping) of the step's sweeps in the order ``grouping``
    (``domain``: each disk's slab, read with SLABS only); ``partial`` holds the per-block (or
    per-slab) sums."""
    if grouping == SLABS:
        n_domains = domain.max() + 1 if domain.shape[0] else 1
        order, ptr = domain_gs.domain_contacts(p.i, p.j, p.kind, p.active, b.seg_body,
                                               b.line_inv_mass, domain, n_domains)
        return order, ptr, np.zeros(1, np.int64), np.zeros((n_domains, 5)), grouping
    if grouping == COLOURED:
        order, ptr = coloured_gs.colour_contacts(p.i, p.j, p.kind, p.active, b.seg_body,
                                                 b.line_inv_mass, b.v.shape[0])
    else:
        order, ptr = coloured_gs.serial_groups(p.active)
    offsets = coloured_gs.block_offsets(ptr)
    partial = np.zeros((max(offsets[-1], 1), 5))
    return order, ptr, offsets, partial, grouping


STALL_FACTOR = 0.9
"""A window of ``stall_sweeps`` sweeps whose lowest measure is above this fraction of the
lowest before it made no progress: the sweeps have stalled."""


@njit(cache=True)
def converged_after(params, sweeps, measure):
    """The stopping rule: the sweep's measure under the tolerance, after min_sweeps."""
    return measure < params.tolerance and sweeps >= params.min_sweeps


@njit(cache=True)
def measured_sweep(groups, rows, params, sweeps, previous_sum_n):
    """Sweep number ``sweeps`` (0-based; backward every second one if ``params.symmetric``)
    over ``groups`` (:func:`sweep_groups`); returns (measure, ΣN to keep)."""
    order, ptr, offsets, partial, grouping = groups
    backward = params.symmetric and (sweeps % 2 == 1)
    if grouping == SLABS:
        sums = domain_gs.sweep(order, ptr, rows, backward, params.relaxation, params.measure,
                               partial)
    else:
        sums = coloured_gs.sweep(order, ptr, offsets, rows, backward, params.relaxation,
                                 params.measure, partial)
    change, size, sum_n, du_max, du_sq = sums
    return sweep_measure(params.measure, change, size, sum_n, du_max, du_sq, order.shape[0],
                         previous_sum_n)


@njit(cache=True)
def solve(p, b, params, grouping, domain):
    """Sweeps in the order ``grouping`` (SERIAL, COLOURED or SLABS; ``domain``: (n,) int64, each
    disk's slab, :func:`~slidesim.engine.domain_gs.disk_domains`, read with SLABS only) until
    the convergence measure < tolerance (after ``min_sweeps``), ``max_sweeps``, or a stall
    (``params.stall_sweeps`` > 0: a window of that many sweeps whose lowest measure is above
    STALL_FACTOR × the lowest before it; not converged). On entry ``b`` holds the warm-started
    velocities, on return v⁺, and ``p.impulse`` the solution. Returns (sweeps, final measure, converged); a NaN measure stops
    the sweeps (not converged)."""
    groups = sweep_groups(p, b, grouping, domain)
    rows = pack(p, b, DISK_DISK)
    sweeps = 0
    measure = 0.0
    converged = groups[0].shape[0] == 0
    previous_sum_n = 0.0
    best_before = np.inf  # the lowest measure before the current window, and in it
    best_in_window = np.inf
    while not converged and sweeps < params.max_sweeps:
        measure, previous_sum_n = measured_sweep(groups, rows, params, sweeps, previous_sum_n)
        sweeps += 1
        if np.isnan(measure):
            break
        converged = converged_after(params, sweeps, measure)
        best_in_window = min(best_in_window, measure)
        if params.stall_sweeps > 0 and sweeps % params.stall_sweeps == 0:
            if best_in_window > STALL_FACTOR * best_before:
                break  # stalled: not converged, and more sweeps would not change that soon
            best_before = min(best_before, best_in_window)
            best_in_window = np.inf
    unpack(rows, p, b)
    return sweeps, measure, converged
