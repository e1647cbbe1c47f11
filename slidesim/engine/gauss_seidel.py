"""Nonlinear Gauss–Seidel until converged, in contact order or by colours (SPEC §2 "Solver").

One driver for both orders of :mod:`slidesim.engine.coloured_gs`: the serial sweep is the
degenerate colouring of :func:`~slidesim.engine.coloured_gs.serial_groups` (every contact in
the serial tail), the coloured one :func:`~slidesim.engine.coloured_gs.colour_contacts`. The
local solutions are those of :func:`slidesim.engine.nlgs.sweep_range` (eqs. 2.40–2.42,
2.64–2.67, 2.70), on the step's rows (:mod:`slidesim.engine.contact_rows`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.engine import coloured_gs
from slidesim.engine.contact_rows import pack, unpack
from slidesim.engine.nlgs import sweep_measure
from slidesim.state import DISK_DISK


@njit(cache=True)
def sweep_groups(p, b, coloured):
    """(order, colour_ptr, offsets, partial) of the step's sweeps: the coloured groups if
    ``coloured``, else the serial order; ``partial`` holds the per-block sums."""
    if coloured:
        order, colour_ptr = coloured_gs.colour_contacts(p.i, p.j, p.kind, p.active, b.seg_body,
                                                        b.line_inv_mass, b.v.shape[0])
    else:
        order, colour_ptr = coloured_gs.serial_groups(p.active)
    offsets = coloured_gs.block_offsets(colour_ptr)
    partial = np.zeros((max(offsets[-1], 1), 5))
    return order, colour_ptr, offsets, partial


@njit(cache=True)
def converged_after(params, sweeps, measure):
    """The stopping rule: the sweep's measure under the tolerance, after min_sweeps."""
    return measure < params.tolerance and sweeps >= params.min_sweeps


@njit(cache=True)
def measured_sweep(groups, rows, params, sweeps, previous_sum_n):
    """Sweep number ``sweeps`` (0-based; backward every second one if ``params.symmetric``)
    over ``groups`` = (order, colour_ptr, offsets, partial); returns (measure, ΣN to keep)."""
    order, colour_ptr, offsets, partial = groups
    backward = params.symmetric and (sweeps % 2 == 1)
    change, size, sum_n, du_max, du_sq = coloured_gs.sweep(order, colour_ptr, offsets, rows,
                                                           backward, params.relaxation,
                                                           params.measure, partial)
    return sweep_measure(params.measure, change, size, sum_n, du_max, du_sq, order.shape[0],
                         previous_sum_n)


@njit(cache=True)
def solve(p, b, params, coloured):
    """Sweeps until the convergence measure < tolerance (after ``min_sweeps``) or
    ``max_sweeps``. On entry ``b`` holds the warm-started velocities, on return v⁺, and
    ``p.impulse`` the solution. Returns (sweeps, final measure, converged); a NaN measure stops
    the sweeps (not converged)."""
    groups = sweep_groups(p, b, coloured)
    rows = pack(p, b, DISK_DISK)
    sweeps = 0
    measure = 0.0
    converged = groups[0].shape[0] == 0
    previous_sum_n = 0.0
    while not converged and sweeps < params.max_sweeps:
        measure, previous_sum_n = measured_sweep(groups, rows, params, sweeps, previous_sum_n)
        sweeps += 1
        if np.isnan(measure):
            break
        converged = converged_after(params, sweeps, measure)
    unpack(rows, p, b)
    return sweeps, measure, converged
