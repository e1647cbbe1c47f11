"""Geometric deposition of disks into the domains of a cross-section (thesis 3.2.2, SPEC §4).

Disks are placed one by one, each at the lowest position (least potential energy: lowest centre
y) where it touches two objects — placed disks, boundary edges of its domain polygon, section
lines, or their vertices — without overlapping anything and fully inside its domain. Domains are
filled bottom-up (by the polygon's lowest y). A domain's boundary is a wall for its own disks, so a
domain resting on one filled before it is supported through their shared edge (disks stay inside
their own polygon, as required downstream for per-domain parameters).

Algorithm (per domain, ``_deposit_kernel``):

* state: placed disks and the polygon/line vertices (as disks of radius 0) in a cell grid of size
  h = 2 (r_max + gap); an *active* subset — objects that a disk of radius r_min could still touch
  at a valid position — in a second, doubly linked cell grid;
* a new disk of radius r: candidate centres are the intersections of the circles of radius
  r_i + r + gap around pairs of active objects, of such circles with the edges/lines offset by
  r + gap, and of pairs of offset edges (corners). Candidates are pruned by a lower bound on their
  y, and only those below the best valid one found so far are checked (cell grid: O(1) each);
* after a placement the active objects near the new disk are re-examined: an object is retired
  when a probe disk of radius r_min touching it is blocked at every contact angle (the endpoints
  of the arcs blocked by its neighbours and 8 uniform angles are tried). A larger disk touching it
  at the same point contains the probe, so a retired object can never be touched again.

Cost per disk: O(active × neighbours); the active set is the free surface of the deposit.

The package: :mod:`~slidesim.scene.deposition.layout` (:class:`Packing`, the kernels'
containers), :mod:`~slidesim.scene.deposition.kernel_grid` and
:mod:`~slidesim.scene.deposition.kernel_place` (the numba kernels),
:mod:`~slidesim.scene.deposition.walls` (a domain's walls) and
:mod:`~slidesim.scene.deposition.fill` (:func:`deposit`). Every name is importable from here.
"""

from __future__ import annotations

from slidesim.scene.deposition.fill import _deposit_domain, deposit
from slidesim.scene.deposition.kernel_grid import (_arc_free, _cell, _insert_active, _insert_all,
                                                 _inside_polygon, _is_valid,
                                                 _point_segment_distance, _remove_active)
from slidesim.scene.deposition.kernel_place import (_deposit_kernel, _lowest_position,
                                                  _retire_near, _start)
from slidesim.scene.deposition.layout import (_DONE_FULL, _DONE_TARGET, _MAX_CELLS, _NEED_MORE,
                                             _OVERFLOW, Packing, _Grid, _Params, _State, _Walls)
from slidesim.scene.deposition.walls import (_bin_pass, _bin_segments, _domain_walls,
                                            _segment_pairs)

__all__ = ["Packing", "deposit"]
_PRIVATE = (_deposit_domain, _arc_free, _cell, _insert_active, _insert_all, _inside_polygon,
            _is_valid, _point_segment_distance, _remove_active, _deposit_kernel,
            _lowest_position, _retire_near, _start, _DONE_FULL, _DONE_TARGET, _MAX_CELLS,
            _NEED_MORE, _OVERFLOW, _Grid, _Params, _State, _Walls, _bin_pass, _bin_segments,
            _domain_walls, _segment_pairs)
"""The private helpers, re-exported where code written against the single module finds them."""
