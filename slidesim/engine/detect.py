"""Contact detection (SPEC §2 step 1): linked cells for disk pairs, a sweep over segments.

Kernels fill fixed-capacity buffers and return how many candidates they found; when that count
exceeds the capacity the caller (:class:`slidesim.engine.neighbour_list.Detector`, which keeps
the candidates as a Verlet list between steps) grows the buffers and runs them again (never a
silent truncation).
Cost: O(n) for disk pairs with the cell grid (cells of size 2 r_max + alert), O(n · segments)
with a bounding-box rejection for lines (sections have tens of segments).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from slidesim.state import DISK_DISK, DISK_LINE


class CellGrid(NamedTuple):
    """A uniform grid over the disks' bounding box (or the periodic strip).

    origin_x, origin_y: m; size: m, cell edge; nx, ny: cell counts; periodic: wrap cells in x.
    """

    origin_x: float
    origin_y: float
    size: float
    nx: int
    ny: int
    periodic: bool


class Candidates(NamedTuple):
    """Output buffers of the detection kernels (capacity = len(i))."""

    i: np.ndarray  # (cap,) int32
    j: np.ndarray  # (cap,) int32
    kind: np.ndarray  # (cap,) int8
    normal: np.ndarray  # (cap, 2)
    gap: np.ndarray  # (cap,) m
    shift: np.ndarray  # (cap,) m


def make_grid(x: np.ndarray, r: np.ndarray, alert: float,
              periodic_x: tuple[float, float] | None) -> CellGrid:
    """Choose the cell grid; at most about 4 cells per disk, so memory stays O(n)."""
    size = 2.0 * float(r.max()) + alert
    if periodic_x is not None:
        x0, x1 = periodic_x
        width = x1 - x0
    else:
        x0 = float(x[:, 0].min()) - size
        width = float(x[:, 0].max()) - x0 + size
    y0 = float(x[:, 1].min()) - size
    height = float(x[:, 1].max()) - y0 + size
    max_cells = 4 * len(r) + 64
    while (width / size + 1) * (height / size + 1) > max_cells:
        size *= 1.5
    nx = max(int(width // size), 1)
    if periodic_x is not None:
        size_x = width / nx  # ≥ size: an integer number of cells spans the period exactly
        ny = int(height // size) + 1
        return CellGrid(x0, y0, size_x, nx, ny, True)
    return CellGrid(x0, y0, size, nx + 1, int(height // size) + 1, False)


@njit(cache=True)
def _bin_disks(x, grid):
    n = x.shape[0]
    ncell = grid.nx * grid.ny
    cell_of = np.empty(n, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for k in range(n):
        cx = int((x[k, 0] - grid.origin_x) // grid.size)
        cy = int((x[k, 1] - grid.origin_y) // grid.size)
        if grid.periodic:
            cx = cx % grid.nx
        cx = min(max(cx, 0), grid.nx - 1)
        cy = min(max(cy, 0), grid.ny - 1)
        c = cy * grid.nx + cx
        cell_of[k] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    order = np.empty(n, np.int64)
    fill = count[:-1].copy()
    for k in range(n):
        c = cell_of[k]
        order[fill[c]] = k
        fill[c] += 1
    return cell_of, start, order


@njit(cache=True)
def detect_disk_pairs(x, r, alert, grid, period, out):
    """Disk–disk candidates with gap < alert (gap = |x_i − x_j| − r_i − r_j).

    Returns the number found (may exceed the capacity: then nothing past it was written).
    ``period`` is the box width in x when ``grid.periodic`` (minimum image), else unused.
    """
    cap = out.i.shape[0]
    cell_of, start, order = _bin_disks(x, grid)
    found = 0
    neighbours = np.empty(3, np.int64)
    for a in range(x.shape[0]):
        ca = cell_of[a]
        cxa = ca % grid.nx
        cya = ca // grid.nx
        # distinct neighbour columns (with few periodic columns, −1 and +1 may coincide)
        nn = 0
        for dx in (-1, 0, 1):
            cx = cxa + dx
            if grid.periodic:
                cx = cx % grid.nx
            elif cx < 0 or cx >= grid.nx:
                continue
            dup = False
            for q in range(nn):
                if neighbours[q] == cx:
                    dup = True
            if not dup:
                neighbours[nn] = cx
                nn += 1
        for dy in (-1, 0, 1):
            cy = cya + dy
            if cy < 0 or cy >= grid.ny:
                continue
            for q in range(nn):
                c = cy * grid.nx + neighbours[q]
                for s in range(start[c], start[c + 1]):
                    b = order[s]
                    if b <= a:
                        continue
                    ddx = x[a, 0] - x[b, 0]
                    shift = 0.0
                    if grid.periodic:
                        shift = period * np.floor(ddx / period + 0.5)
                        ddx -= shift
                    ddy = x[a, 1] - x[b, 1]
                    reach = r[a] + r[b] + alert
                    dist2 = ddx * ddx + ddy * ddy
                    if dist2 >= reach * reach:
                        continue
                    dist = np.sqrt(dist2)
                    gap = dist - r[a] - r[b]
                    if gap < alert:
                        if found < cap:
                            out.i[found] = a
                            out.j[found] = b
                            out.kind[found] = DISK_DISK
                            if dist > 0.0:
                                out.normal[found, 0] = ddx / dist
                                out.normal[found, 1] = ddy / dist
                            else:
                                out.normal[found, 0] = 0.0
                                out.normal[found, 1] = 1.0
                            out.gap[found] = gap
                            out.shift[found] = shift
                        found += 1
    return found


@njit(cache=True)
def segment_closest(px, py, ax, ay, bx, by):
    """Closest point of segment [a, b] to p; returns (qx, qy, parameter s in [0, 1])."""
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    s = ((px - ax) * ex + (py - ay) * ey) / ee if ee > 0.0 else 0.0
    s = min(max(s, 0.0), 1.0)
    return ax + s * ex, ay + s * ey, s


@njit(cache=True)
def disk_segment_gap(px, py, r, ax, ay, bx, by, periodic, period):
    """Gap (m) of a disk to a segment, and the x shift of the disk image that gives it.

    In a box periodic in x the disk is also seen at x ± period (a wall longer than the period,
    or one that has moved along x, must not lose the disks beyond its ends).
    Returns (gap, dx, dy, shift) with (dx, dy) from the closest point to the image centre.
    """
    best_gap = np.inf
    best_dx = 0.0
    best_dy = 0.0
    best_shift = 0.0
    n_images = 3 if periodic else 1
    for m in range(n_images):
        shift = 0.0 if m == 0 else (period if m == 1 else -period)
        qx, qy, _ = segment_closest(px + shift, py, ax, ay, bx, by)
        dx = px + shift - qx
        dy = py - qy
        gap = np.sqrt(dx * dx + dy * dy) - r
        if gap < best_gap:
            best_gap = gap
            best_dx = dx
            best_dy = dy
            best_shift = shift
    return best_gap, best_dx, best_dy, best_shift


@njit(cache=True)
def detect_disk_segments(x, r, alert, seg_a, seg_b, periodic, period, out, offset):
    """Disk–segment candidates with gap < alert (gap = distance to the segment − r).

    The normal points from the closest point of the segment to the disk centre: the segment's
    normal on its interior (a flat interface, SPEC §1), radial at its end points. Writes from
    position ``offset`` of the buffers; returns offset + the number found. ``shift`` records
    the x offset of the periodic image of the disk that touches the segment.
    """
    cap = out.i.shape[0]
    found = offset
    for l in range(seg_a.shape[0]):
        ax, ay = seg_a[l, 0], seg_a[l, 1]
        bx, by = seg_b[l, 0], seg_b[l, 1]
        xmin = min(ax, bx)
        xmax = max(ax, bx)
        ymin = min(ay, by)
        ymax = max(ay, by)
        ex = bx - ax
        ey = by - ay
        elen = np.sqrt(ex * ex + ey * ey)
        for k in range(x.shape[0]):
            reach = r[k] + alert
            px = x[k, 0]
            py = x[k, 1]
            if py < ymin - reach or py > ymax + reach:
                continue
            if not periodic and (px < xmin - reach or px > xmax + reach):
                continue
            gap, dx, dy, shift = disk_segment_gap(px, py, r[k], ax, ay, bx, by, periodic, period)
            if gap < alert:
                if found < cap:
                    dist = gap + r[k]
                    out.i[found] = k
                    out.j[found] = l
                    out.kind[found] = DISK_LINE
                    if dist > 1e-12 * elen:
                        out.normal[found, 0] = dx / dist
                        out.normal[found, 1] = dy / dist
                    else:  # centre on the segment: use its left normal
                        out.normal[found, 0] = -ey / elen
                        out.normal[found, 1] = ex / elen
                    out.gap[found] = gap
                    out.shift[found] = shift
                found += 1
    return found


def allocate(capacity: int) -> Candidates:
    return Candidates(np.empty(capacity, np.int32), np.empty(capacity, np.int32),
                      np.empty(capacity, np.int8), np.empty((capacity, 2)), np.empty(capacity),
                      np.empty(capacity))
