"""The deposit (:class:`Packing`) and the containers the deposition kernels share: the cell
grid, the walls of a domain, the kernel state and parameters, the kernel status codes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np


# kernel status codes
_NEED_MORE = 0      # the batch of diameters is used up: draw more and call again
_DONE_TARGET = 1    # target solid fraction reached
_DONE_FULL = 2      # max_misses consecutive draws did not fit, or nothing is active
_OVERFLOW = 3       # disk capacity reached (cannot happen with the area bound; never silent)

_MAX_CELLS = 50_000_000


@dataclass
class Packing:
    """A deposit: disks as struct-of-arrays.

    x: (n, 2) m centres; r: (n,) m radii; domain: (n,) int32 index into ``domain_names``; disks
    are in deposition order (bottom-up by domain). ``solid_fraction``: domain name → disk area /
    polygon area; ``misses``: domain name → rejected draws at the end of its filling.
    """

    x: np.ndarray
    r: np.ndarray
    domain: np.ndarray
    domain_names: list[str]
    solid_fraction: dict[str, float] = field(default_factory=dict)
    misses: dict[str, int] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.r)


class _Grid(NamedTuple):
    x0: float
    y0: float
    h: float
    nx: int
    ny: int


class _Walls(NamedTuple):
    seg_a: np.ndarray       # (S, 2) m start points
    seg_b: np.ndarray       # (S, 2) m end points
    sided: np.ndarray       # (S,) int8: 1 polygon edge (interior on the left), 0 two-sided line
    cell_start: np.ndarray  # (ncell + 1,) int64 CSR of segments near each cell
    cell_ids: np.ndarray    # (nnz,) int64
    pair_i: np.ndarray      # (P,) int64 segment pairs close enough to hold a disk between them
    pair_j: np.ndarray
    cell_inside: np.ndarray  # (ncell,) int8: 1 inside, 0 outside, -1 crossed by an edge (test)


class _State(NamedTuple):
    x: np.ndarray         # (cap, 2) m
    r: np.ndarray         # (cap,) m
    kind: np.ndarray      # (cap,) int8: 0 disk, 1 vertex (radius 0)
    vseg: np.ndarray      # (cap, 2) int64: a vertex's own segments (-1 none)
    head_all: np.ndarray  # (ncell,) int64 singly linked list of all objects
    next_all: np.ndarray  # (cap,)
    head_act: np.ndarray  # (ncell,) int64 doubly linked list of active objects
    anext: np.ndarray
    aprev: np.ndarray
    active: np.ndarray    # (cap,) bool
    rhead: np.ndarray     # (ny,) int64 doubly linked list of the active objects per cell row
    rnext: np.ndarray
    rprev: np.ndarray
    act_list: np.ndarray  # (cap,) int64 compact list of the active objects ...
    act_pos: np.ndarray   # (cap,) int64 ... and each one's place in it
    seg_stamp: np.ndarray  # (S,) int64 dedupe marks
    counters: np.ndarray  # int64 [n objects, n disks, misses, stamp, n active]
    area: np.ndarray      # float64 [placed disk area]


class _Params(NamedTuple):
    r_probe: float       # smallest radius still to come (retirement probe), m
    gap: float           # clearance between objects, m
    eps: float           # relative contact tolerance
    max_misses: int
    target_area: float   # m², inf for "until full"
