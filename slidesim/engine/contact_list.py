"""The step's contact list from its candidates (SPEC §2 step 1): what each pair carries over
from the last step and what its interaction table entry gives it.

- warm start: the impulses of the pairs already in the last step's list, matched by pair key;
- bonds: the position of each intact bond's pair among the candidates;
- parameters: μ_s, μ_r and the restitution coefficients of each pair, from the (G, G) tables
  of :class:`~slidesim.interactions.InteractionTable` by the groups of its two bodies.

One pass each over arrays sorted by pair key, in place of a dozen NumPy passes and temporaries
a step (the same values: a key match is exact, a table look-up a copy).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slidesim.state import DISK_DISK


@njit(cache=True)
def warm_start(key, previous_key, previous_impulse):
    """(c, 3) impulses: the last step's where its sorted ``previous_key`` holds the pair's key,
    0 elsewhere (N·s, N·s, N·m·s)."""
    out = np.zeros((key.shape[0], 3))
    n_previous = previous_key.shape[0]
    if n_previous == 0:
        return out
    where = np.searchsorted(previous_key, key)
    for m in range(key.shape[0]):
        p = where[m]
        if p < n_previous and previous_key[p] == key[m]:
            out[m, 0] = previous_impulse[p, 0]
            out[m, 1] = previous_impulse[p, 1]
            out[m, 2] = previous_impulse[p, 2]
    return out


@njit(cache=True)
def positions(key, wanted):
    """Index of each ``wanted`` key in the sorted ``key``, or −1 where it is absent."""
    out = np.full(wanted.shape[0], -1, np.int64)
    if key.shape[0] == 0:
        return out
    where = np.searchsorted(key, wanted)
    for b in range(wanted.shape[0]):
        p = where[b]
        if p < key.shape[0] and key[p] == wanted[b]:
            out[b] = p
    return out


@njit(cache=True)
def pair_parameters(i, j, kind, disk_group, segment_group, mu_s_table, mu_r_table,
                    restitution_n, restitution_t, restitution_w):
    """μ_s (c,), μ_r (c,) and the restitution (c, 3) (ρ_n, ρ_t, ρ_w) of each pair, from the
    tables at (group of i, group of j): j's domain for a disk, its line's group for a segment."""
    c = i.shape[0]
    mu_s = np.empty(c)
    mu_r = np.empty(c)
    restitution = np.empty((c, 3))
    for m in range(c):
        gi = disk_group[i[m]]
        gj = disk_group[j[m]] if kind[m] == DISK_DISK else segment_group[j[m]]
        mu_s[m] = mu_s_table[gi, gj]
        mu_r[m] = mu_r_table[gi, gj]
        restitution[m, 0] = restitution_n[gi, gj]
        restitution[m, 1] = restitution_t[gi, gj]
        restitution[m, 2] = restitution_w[gi, gj]
    return mu_s, mu_r, restitution
