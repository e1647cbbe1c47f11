"""Graph-coloured nonlinear Gauss–Seidel: the sweeps of :mod:`slidesim.engine.nlgs` on both
cores.

Two contacts that share no body can be solved at the same time: their local problems
(:func:`slidesim.engine.nlgs.sweep_range`, eqs. 2.40–2.42, 2.64–2.67, 2.70) read and write
disjoint velocities. The contacts are coloured greedily (in contact order, each takes the
lowest colour that neither of its bodies has yet) and a sweep visits the colours one after the
other, the contacts of a colour in parallel (``prange``). A line body with an imposed velocity
is not written by the solver, so it does not conflict; contacts on a line that moves under the
contact forces (a free or force-driven axis) are solved one after the other after the colours.

Within a colour the result does not depend on the order, so a sweep's result is the same for
any number of threads, bit for bit; the convergence sums are added in fixed blocks for the same
reason. The order differs from the serial sweep's (contact order), so the two methods follow
different, equally valid Gauss–Seidel paths and agree to the tolerance, not to the bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from slidesim.engine.nlgs import sweep_range
from slidesim.state import DISK_DISK

MAX_COLOURS = 63
"""Colours available to the greedy colouring (bit masks of an int64); a contact that finds
none free joins the serial tail."""
BLOCK = 256
"""Contacts per parallel block; also the blocks of the fixed-order convergence sums."""
PARALLEL_MIN = 8 * BLOCK
"""A colour with fewer contacts is swept on one thread (a parallel launch costs more than it
saves there); the result is the same bit for bit."""


@njit(cache=True)
def colour_contacts(i, j, kind, active, seg_body, line_inv_mass, n_disks):
    """Greedy colouring of the active contacts.

    Returns (order, colour_ptr): the contact indices grouped by colour, in contact order
    within a colour, colour k at order[colour_ptr[k]:colour_ptr[k+1]]; the last group
    (index MAX_COLOURS) is the serial tail of the contacts on moving lines and of those
    left without a colour.
    """
    nc = i.shape[0]
    used = np.zeros(n_disks, np.int64)
    colour = np.full(nc, -1, np.int64)
    count = np.zeros(MAX_COLOURS + 2, np.int64)
    for c in range(nc):
        if not active[c]:
            continue
        a = i[c]
        if kind[c] == DISK_DISK:
            mask = used[a] | used[j[c]]
        else:
            body = seg_body[j[c]]
            if line_inv_mass[body, 0] != 0.0 or line_inv_mass[body, 1] != 0.0:
                colour[c] = MAX_COLOURS
                count[MAX_COLOURS + 1] += 1
                continue
            mask = used[a]
        k = 0
        while k < MAX_COLOURS and (mask >> k) & 1:
            k += 1
        colour[c] = k
        count[k + 1] += 1
        if k < MAX_COLOURS:
            bit = np.int64(1) << k
            used[a] |= bit
            if kind[c] == DISK_DISK:
                used[j[c]] |= bit
    return grouped(colour, count)


@njit(cache=True)
def grouped(group, count):
    """(order, ptr): the contacts c with group[c] ≥ 0 in group order, in contact order within a
    group, group k at order[ptr[k]:ptr[k+1]]; ``count[k + 1]`` holds group k's size."""
    ptr = np.cumsum(count)
    fill = ptr[:-1].copy()
    order = np.empty(ptr[-1], np.int64)
    for c in range(group.shape[0]):
        k = group[c]
        if k >= 0:
            order[fill[k]] = c
            fill[k] += 1
    return order, ptr


@njit(cache=True)
def serial_groups(active):
    """The serial sweep as a degenerate colouring: every active contact, in contact order, in
    the serial tail (no colour), so :func:`sweep` is one plain Gauss–Seidel sweep."""
    order = np.flatnonzero(active).astype(np.int64)
    colour_ptr = np.zeros(MAX_COLOURS + 2, np.int64)
    colour_ptr[-1] = order.shape[0]
    return order, colour_ptr


@njit(inline="always")
def _block(q, start, stop, order, rows, relax, measure, partial, block0):
    """Solve block q of the colour order[start:stop]; its sums go to partial[block0 + q]."""
    first = start + q * BLOCK
    change, size, sum_n, du_max, du_sq = sweep_range(order, first, min(stop, first + BLOCK),
                                                     rows, False, relax, measure)
    partial[block0 + q, 0] = change
    partial[block0 + q, 1] = size
    partial[block0 + q, 2] = sum_n
    partial[block0 + q, 3] = du_max
    partial[block0 + q, 4] = du_sq


@njit(cache=True, parallel=True)
def _colour_pass(start, stop, order, rows, relax, measure, partial, block0):
    """Solve the contacts order[start:stop] (one colour: no shared body) in parallel blocks."""
    for q in prange((stop - start + BLOCK - 1) // BLOCK):
        _block(q, start, stop, order, rows, relax, measure, partial, block0)


@njit(cache=True, parallel=True)
def _colours_one_thread(colours, colour_ptr, offsets, order, rows, relax, measure, partial):
    """The colours ``colours`` (each too small to pay a parallel launch) one after the other,
    their blocks in order, in one launch. The contacts of a colour are independent, so the
    bits are those of :func:`_colour_pass`. (A one-iteration parallel loop: its body is
    compiled with non-aliasing arrays, like the parallel blocks.)"""
    for _ in prange(1):
        for col in colours:
            start, stop = colour_ptr[col], colour_ptr[col + 1]
            for q in range((stop - start + BLOCK - 1) // BLOCK):
                _block(q, start, stop, order, rows, relax, measure, partial, offsets[col])


@njit(cache=True)
def block_offsets(colour_ptr):
    n_groups = colour_ptr.shape[0] - 1
    offsets = np.zeros(n_groups + 1, np.int64)
    for k in range(n_groups):
        offsets[k + 1] = offsets[k] + (colour_ptr[k + 1] - colour_ptr[k] + BLOCK - 1) // BLOCK
    return offsets


@njit(cache=True)
def sweep(order, colour_ptr, offsets, rows, backward, relax, measure, partial):
    """One sweep over the groups of :func:`colour_contacts` (or :func:`serial_groups`), the
    colours in reverse if ``backward``, on :class:`~slidesim.engine.contact_rows.Rows`;
    returns the sums of :func:`slidesim.engine.nlgs.sweep_range`, added in a fixed order."""
    n_colours = colour_ptr.shape[0] - 2
    if colour_ptr[n_colours] == 0:  # no colour (the serial order): one plain sweep of the tail
        return sweep_range(order, 0, colour_ptr[n_colours + 1], rows, backward, relax, measure)
    tail = (0.0, 0.0, 0.0, 0.0, 0.0)
    if backward:
        tail = sweep_range(order, colour_ptr[n_colours], colour_ptr[n_colours + 1], rows, True,
                           relax, measure)
    small = np.empty(n_colours, np.int64)  # a run of small colours, swept in one launch
    n_small = 0
    for k in range(n_colours):
        col = n_colours - 1 - k if backward else k
        n_col = colour_ptr[col + 1] - colour_ptr[col]
        if n_col >= PARALLEL_MIN:
            if n_small:
                _colours_one_thread(small[:n_small], colour_ptr, offsets, order, rows, relax,
                                    measure, partial)
                n_small = 0
            _colour_pass(colour_ptr[col], colour_ptr[col + 1], order, rows, relax, measure,
                         partial, offsets[col])
        elif n_col > 0:
            small[n_small] = col
            n_small += 1
    if n_small:
        _colours_one_thread(small[:n_small], colour_ptr, offsets, order, rows, relax, measure,
                            partial)
    if not backward:
        tail = sweep_range(order, colour_ptr[n_colours], colour_ptr[n_colours + 1], rows, False,
                           relax, measure)
    change, size, sum_n, du_max, du_sq = tail
    for q in range(offsets[n_colours]):
        change += partial[q, 0]
        size += partial[q, 1]
        sum_n += partial[q, 2]
        if partial[q, 3] > du_max:
            du_max = partial[q, 3]
        du_sq += partial[q, 4]
    return change, size, sum_n, du_max, du_sq
