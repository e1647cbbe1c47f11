"""Edits of a scene between steps: bonds cemented, disks removed (erosion), lines removed.

Each edit keeps the contact list, the bonds and the per-disk state of the loads consistent, so
that the next step continues as if the scene had been built that way (warm-start impulses of the
surviving pairs are kept). :class:`~slidesim.simulation.Simulation` calls them
(``create_bonds``, ``remove_disks``, ``remove_line``).
"""

from __future__ import annotations

import numpy as np

from slidesim.engine import bonds as bond_kernels
from slidesim.state import DISK_DISK, DISK_LINE, Bonds, Contacts
from slidesim.step import STATE_FIELDS, pair_keys, second_group

def create_bonds(sim) -> int:
    """See :meth:`Simulation.create_bonds`."""
    disks, segs = sim.disks, sim.segments
    if disks.n == 0:
        return 0
    table = sim.table.arrays()
    reach = float(np.max(table["delta_cre"])) * 2.0 * float(disks.r.max())
    cand = sim.detector.detect(disks.x, disks.r, segs.a, segs.b, reach, sim.periodic_x)
    i, j, kind = cand.i.copy(), cand.j.copy(), cand.kind.copy()
    rj = np.where(kind == DISK_DISK, disks.r[np.where(kind == DISK_DISK, j, 0)], disks.r[i])
    length = disks.r[i] + rj  # r_i + r_j, or 2 r_i on a line
    gi = disks.group[i]
    gj = second_group(sim, j, kind)
    sigma_a = table["sigma_a"][gi, gj]
    new = (sigma_a > 0) & (cand.gap < table["delta_cre"][gi, gj] * length)
    key = pair_keys(disks.n, segs.n, i, j, kind)
    if sim.bonds.n:
        new &= ~np.isin(key, sim.bonds.key)
    sel = np.flatnonzero(new)
    anchor_i, anchor_j = bond_kernels.bond_anchors(disks.x, disks.theta, disks.r, segs.a, i[sel],
                                                   j[sel], kind[sel], cand.normal[sel],
                                                   cand.gap[sel], cand.shift[sel])
    added = Bonds(i=i[sel], j=j[sel], kind=kind[sel], key=key[sel], anchor_i=anchor_i,
                  anchor_j=anchor_j, length=length[sel], strength=sigma_a[sel] * length[sel],
                  eps_n=table["eps_n"][gi, gj][sel], eps_t=table["eps_t"][gi, gj][sel],
                  gap0=cand.gap[sel].copy())
    merged = Bonds(**{name: np.concatenate([getattr(sim.bonds, name), getattr(added, name)])
                      for name in STATE_FIELDS["bonds"]})
    order = np.argsort(merged.key, kind="stable")
    sim.bonds = Bonds(**{name: getattr(merged, name)[order] for name in STATE_FIELDS["bonds"]})
    sim.contacts = Contacts.empty()  # bond indices changed: next detection re-attaches them
    return len(sel)


def _renumber(i, j, kind, new_index):
    """Pair indices after a removal of disks; ``alive`` is false where a disk was removed."""
    second_is_disk = kind == DISK_DISK
    i_new = new_index[i]
    j_new = np.where(second_is_disk, new_index[np.where(second_is_disk, j, 0)], j)
    alive = (i_new >= 0) & (j_new >= 0)
    return i_new.astype(np.int32), j_new.astype(np.int32), alive


def remove_disks(sim, mask: np.ndarray) -> int:
    """Remove disks (erosion), remapping bonds, warm-start impulses, index-based loads and the
    removal listeners (:meth:`Simulation.on_remove_disks`)."""
    n_removed = int(mask.sum())
    if n_removed == 0:
        return 0
    keep = ~mask
    new_index = np.cumsum(keep) - 1
    new_index[mask] = -1
    sim.disks.keep(keep)
    n_new, ns = sim.disks.n, sim.segments.n
    b = sim.bonds
    bi, bj, alive = _renumber(b.i, b.j, b.kind, new_index)
    b.keep(alive)
    b.i, b.j = bi[alive], bj[alive]
    b.key = pair_keys(n_new, ns, b.i, b.j, b.kind)
    b.keep(np.argsort(b.key, kind="stable"))
    c = sim.contacts
    ci, cj, alive = _renumber(c.i, c.j, c.kind, new_index)
    kept = Contacts(i=ci[alive], j=cj[alive], kind=c.kind[alive],
                    key=pair_keys(n_new, ns, ci[alive], cj[alive], c.kind[alive]),
                    normal=c.normal[alive], gap=c.gap[alive], shift=c.shift[alive],
                    impulse=c.impulse[alive], mu_s=c.mu_s[alive], mu_r=c.mu_r[alive],
                    bond=np.full(int(alive.sum()), -1, np.int32))
    order = np.argsort(kept.key, kind="stable")
    sim.contacts = Contacts(*(getattr(kept, f)[order] for f in STATE_FIELDS["contacts"]))
    for follower in (*sim.loads, *sim.contact_modifiers):  # per-disk state follows the renumbering
        if hasattr(follower, "remap"):
            follower.remap(new_index)
    for listener in tuple(sim.removal_listeners):  # Simulation.on_remove_disks
        listener(new_index)
    return n_removed


def _without_line_pairs(pairs, keep_segment, new_segment, n_disks: int, n_segments: int):
    """Index and key arrays of ``pairs`` (Contacts or Bonds) without the pairs on removed
    segments, the others renumbered and re-keyed; returns (kept mask, new j, new key)."""
    on_line = pairs.kind == DISK_LINE
    seg = np.where(on_line, pairs.j, 0)
    alive = ~on_line | keep_segment[seg] if len(keep_segment) else ~on_line
    j = np.where(on_line, new_segment[seg] if len(new_segment) else 0, pairs.j)
    j = j.astype(np.int32)[alive]
    key = pair_keys(n_disks, n_segments, pairs.i[alive], j, pairs.kind[alive])
    return alive, j, key


def remove_line(sim, body: int) -> None:
    """Remove line body ``body``, its segments, the contacts and bonds on them and its group
    (see :meth:`Simulation.remove_line`)."""
    segs, lines = sim.segments, sim.lines
    keep_segment = segs.body != body
    new_segment = np.cumsum(keep_segment) - 1
    n_segments = int(keep_segment.sum())
    n_disks = sim.disks.n
    b = sim.bonds
    alive, j, key = _without_line_pairs(b, keep_segment, new_segment, n_disks, n_segments)
    b.keep(alive)
    b.j, b.key = j, key
    b.keep(np.argsort(b.key, kind="stable"))
    c = sim.contacts
    alive, j, key = _without_line_pairs(c, keep_segment, new_segment, n_disks, n_segments)
    kept = Contacts(i=c.i[alive], j=j, kind=c.kind[alive], key=key, normal=c.normal[alive],
                    gap=c.gap[alive], shift=c.shift[alive], impulse=c.impulse[alive],
                    mu_s=c.mu_s[alive], mu_r=c.mu_r[alive],
                    bond=np.full(int(alive.sum()), -1, np.int32))
    order = np.argsort(kept.key, kind="stable")
    sim.contacts = Contacts(*(getattr(kept, f)[order] for f in STATE_FIELDS["contacts"]))
    segs.a, segs.b = segs.a[keep_segment], segs.b[keep_segment]
    segs.body = np.where(segs.body > body, segs.body - 1, segs.body)[keep_segment].astype(np.int32)
    sim.segment_force = sim.segment_force[keep_segment]
    group = sim.table.remove_group(lines.names[body])
    del lines.names[body]
    del sim.drivers[body]
    for name in ("v", "inv_mass", "force", "displacement", "group"):
        setattr(lines, name, np.delete(getattr(lines, name), body, axis=0))
    for owner in (sim.disks, lines):
        owner.group = np.where(owner.group > group, owner.group - 1, owner.group).astype(np.int32)
