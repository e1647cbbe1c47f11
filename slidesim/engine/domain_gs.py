"""Domain-decomposed nonlinear Gauss–Seidel: the serial sweep of :mod:`slidesim.engine.nlgs` in
a permuted order whose parts run on both cores.

The disks are cut into ``DOMAINS`` slabs of equal count along the scene's longer axis. A contact
whose bodies lie in one slab belongs to that slab; a contact across a cut, or on a line that
moves under the contact forces (its velocity is written by every contact on it), belongs to the
interface. A sweep solves the slabs' contacts, each slab in contact order, then the interface's.
Two slabs share no body, so solving them at the same time (``prange``) gives exactly what
solving them one after the other gives: the sweep *is* a serial Gauss–Seidel sweep (eqs.
2.40–2.42, 2.64–2.67, 2.70, :func:`~slidesim.engine.nlgs.sweep_range`), over the contacts in
the order slab 0, slab 1, …, interface. It converges as the serial sweep does, one parallel
launch a sweep; the graph colouring of :mod:`slidesim.engine.coloured_gs` needs one launch a
colour (8–10 a sweep), which a scene of a few thousand contacts cannot pay for.

The result depends on the slab count, not on the number of threads (a slab is always swept
whole by one thread, the sums are added in slab order), so ``DOMAINS`` is fixed rather than
taken from the machine: the same case gives the same bits on 1, 2 or 16 cores.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from slidesim.engine.coloured_gs import grouped
from slidesim.engine.nlgs import sweep_range
from slidesim.state import DISK_DISK

DOMAINS = 2
"""Slabs a sweep runs in parallel: the cores of the machine this package targets (2)."""


@njit(cache=True)
def disk_domains(x, n_domains):
    """(n,) int64 slab of each disk: cuts at the quantiles of the disks' coordinate along the
    longer side of their bounding box (``x``: (n, 2) m); the first ``n // n_domains`` disks in
    that coordinate (ties broken by index) form slab 0, and so on."""
    n = x.shape[0]
    domain = np.zeros(n, np.int64)
    if n == 0 or n_domains < 2:
        return domain
    axis = 0
    if x[:, 1].max() - x[:, 1].min() > x[:, 0].max() - x[:, 0].min():
        axis = 1
    ranked = np.argsort(x[:, axis], kind="mergesort")  # stable: a deterministic tie-break
    for rank in range(n):
        domain[ranked[rank]] = min(rank * n_domains // n, n_domains - 1)
    return domain


@njit(cache=True)
def domain_contacts(i, j, kind, active, seg_body, line_inv_mass, domain, n_domains):
    """(order, domain_ptr): the active contacts grouped by slab, in contact order within one,
    slab d at order[domain_ptr[d]:domain_ptr[d+1]], the interface last
    (order[domain_ptr[n_domains]:domain_ptr[n_domains+1]])."""
    nc = i.shape[0]
    group = np.full(nc, -1, np.int64)
    count = np.zeros(n_domains + 2, np.int64)
    for c in range(nc):
        if not active[c]:
            continue
        d = domain[i[c]]
        if kind[c] == DISK_DISK:
            if domain[j[c]] != d:
                d = n_domains
        else:
            body = seg_body[j[c]]
            if line_inv_mass[body, 0] != 0.0 or line_inv_mass[body, 1] != 0.0:
                d = n_domains
        group[c] = d
        count[d + 1] += 1
    return grouped(group, count)


@njit(cache=True, parallel=True)
def _slabs(order, domain_ptr, rows, backward, relax, measure, partial):
    """Sweep each slab on its own thread; slab d's sums go to partial[d]."""
    for d in prange(domain_ptr.shape[0] - 2):
        change, size, sum_n, du_max, du_sq = sweep_range(order, domain_ptr[d], domain_ptr[d + 1],
                                                         rows, backward, relax, measure)
        partial[d, 0] = change
        partial[d, 1] = size
        partial[d, 2] = sum_n
        partial[d, 3] = du_max
        partial[d, 4] = du_sq


@njit(cache=True)
def sweep(order, domain_ptr, rows, backward, relax, measure, partial):
    """One sweep over the groups of :func:`domain_contacts`: the slabs, then the interface (the
    interface first, then the slabs, each reversed, if ``backward``: the reverse of the forward
    order); returns the sums of :func:`~slidesim.engine.nlgs.sweep_range`, added in slab
    order."""
    n_domains = domain_ptr.shape[0] - 2
    tail = (0.0, 0.0, 0.0, 0.0, 0.0)
    if backward:
        tail = sweep_range(order, domain_ptr[n_domains], domain_ptr[n_domains + 1], rows, True,
                           relax, measure)
    _slabs(order, domain_ptr, rows, backward, relax, measure, partial)
    if not backward:
        tail = sweep_range(order, domain_ptr[n_domains], domain_ptr[n_domains + 1], rows, False,
                           relax, measure)
    change, size, sum_n, du_max, du_sq = tail
    for d in range(n_domains):
        change += partial[d, 0]
        size += partial[d, 1]
        sum_n += partial[d, 2]
        du_max = max(partial[d, 3], du_max)
        du_sq += partial[d, 4]
    return change, size, sum_n, du_max, du_sq
