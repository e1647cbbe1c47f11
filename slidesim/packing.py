"""Dense polydisperse test packings in a box, and a settled pile ready to time or test.

:func:`dense_packing` is a fast geometric deposition (in the spirit of SPEC §4 "geometric
deposition", restricted to a window per site so that it stays O(n)): the sites of a triangular
lattice of pitch d_max are filled row by row; each disk takes the *lowest* non-overlapping
position within half a pitch of its site, among

- the vertical drop at the site (it lands on the highest disk under it, or on the floor);
- the pockets touching two already placed disks;
- the positions touching the floor (or a wall) and one placed disk.

The result is dense, nearly in contact everywhere, but not in equilibrium: :func:`settled_pile`
lets it settle under gravity. 64 000 disks take well under a second once compiled.

Placed disks are binned in square cells of edge d_max (fixed capacity, grown and rerun on
overflow), so every check sees all the disks that can touch the new one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slidesim.errors import InputError
from slidesim.loads.base import DOWNWARD_GRAVITY

@njit(cache=True)
def _free(px, py, r, cand, nc, x, rad, left, right):
    """True if a disk of radius r at (px, py) overlaps none of the candidate disks or walls."""
    if py < r * (1.0 - 1e-9) or px < left + r * (1.0 - 1e-9) or px > right - r * (1.0 - 1e-9):
        return False
    for q in range(nc):
        k = cand[q]
        dx = px - x[k, 0]
        dy = py - x[k, 1]
        s = r + rad[k]
        if dx * dx + dy * dy < s * s * (1.0 - 1e-9):
            return False
    return True


@njit(cache=True)
def _gather(cells, count, cx0, cx1, cy0, cy1, cand):
    """Indices of the placed disks in the cells [cx0, cx1] × [cy0, cy1] into ``cand``."""
    nc = 0
    for cx in range(max(cx0, 0), min(cx1, cells.shape[0] - 1) + 1):
        for cy in range(max(cy0, 0), min(cy1, cells.shape[1] - 1) + 1):
            for q in range(count[cx, cy]):
                cand[nc] = cells[cx, cy, q]
                nc += 1
    return nc


@njit(cache=True)
def _drop(px, py, r, x, rad, cells, count, top_row, pitch, cand):
    """Fall vertically from (px, py): returns (y, k) of the landing on disk k, or (r, −1) on
    the floor. Only landings at or below py count."""
    ncol = cells.shape[0]
    col = min(max(int(px // pitch), 0), ncol - 1)
    top = -1
    for cc in range(max(col - 1, 0), min(col + 1, ncol - 1) + 1):
        top = max(top, top_row[cc])
    cy = top if py > (top + 2) * pitch else min(top, int(py // pitch) + 1)
    best_y = r
    best_k = -1
    while cy >= 0 and (cy + 2) * pitch > best_y:
        nc = _gather(cells, count, col - 1, col + 1, cy, cy, cand)
        for q in range(nc):
            j = cand[q]
            dx = px - x[j, 0]
            s = r + rad[j]
            if abs(dx) < s:
                y = x[j, 1] + math.sqrt(s * s - dx * dx)
                if best_y < y <= py + 1e-9 * s:
                    best_y = y
                    best_k = j
        cy -= 1
    return best_y, best_k


@njit(cache=True)
def _supports_up(px, py, ax, ay, bx, by):
    """True if gravity is balanced by two frictionless contacts at centres a and b: the
    upward direction lies in the cone of the normals (p − a) and (p − b)."""
    n1x = px - ax
    n1y = py - ay
    n2x = px - bx
    n2y = py - by
    cross12 = n1x * n2y - n1y * n2x
    c1 = n1x  # cross(n1, up) with up = (0, 1)
    c2 = -n2x  # cross(up, n2)
    return c1 * cross12 >= 0.0 and c2 * cross12 >= 0.0 and n1y + n2y > 0.0


@njit(cache=True)
def _deposit(rad, sites_x, width, pitch, n_rows, cell_capacity):
    """Place disk k (radius rad[k]): drop it at sites_x[k], then roll it downhill on the disks
    it meets until it rests on two disks, on the floor, or against a wall (see module doc).

    Returns (x, status): status 0 when done, 1 when a cell overflowed, 2 when the grid was
    too short (the wrapper enlarges and reruns).
    """
    n = rad.shape[0]
    x = np.empty((n, 2))
    ncol = max(int(math.ceil(width / pitch)), 1)
    cells = np.empty((ncol, n_rows, cell_capacity), np.int64)
    count = np.zeros((ncol, n_rows), np.int64)
    top_row = -np.ones(ncol, np.int64)
    cand = np.empty(25 * cell_capacity, np.int64)
    left = 0.0
    right = width
    eps = 1e-9
    for k in range(n):
        r = rad[k]
        px = min(max(sites_x[k], left + r), right - r)
        py, j = _drop(px, 1e300, r, x, rad, cells, count, top_row, pitch, cand)
        for _ in range(200):
            if j < 0:
                break  # on the floor
            # roll on support j: P = x_j + R (cos φ, sin φ), downhill towards φ_end
            big_r = r + rad[j]
            phi = math.atan2(py - x[j, 1], px - x[j, 0])
            if px > x[j, 0] or (px == x[j, 0] and k % 2 == 0):
                direction = -1.0
                phi_end = 0.0
            else:
                direction = 1.0
                phi_end = math.pi
            if direction * (phi_end - phi) <= eps:
                # at the side of j already: fall off
                py, j = _drop(px, py, r, x, rad, cells, count, top_row, pitch, cand)
                continue
            first = phi_end
            event = 0  # 0: falls off, 1: another disk, 2: floor or wall
            hit = -1
            col = min(max(int(x[j, 0] // pitch), 0), ncol - 1)
            row = int(x[j, 1] // pitch)
            nc = _gather(cells, count, col - 2, col + 2, row - 2, row + 2, cand)
            tx = -direction * math.sin(phi)  # direction of motion at P
            ty = direction * math.cos(phi)
            tiny = 1e-9 * r
            if ((py <= r + tiny and ty < 0.0) or (px <= left + r + tiny and tx < 0.0)
                    or (px >= right - r - tiny and tx > 0.0)):
                break  # on the floor or against a wall and moving into it
            blocked = False
            for q in range(nc):
                m = cand[q]
                if m == j:
                    continue
                rm = r + rad[m]
                gx = px - x[m, 0]
                gy = py - x[m, 1]
                if gx * gx + gy * gy <= (rm * (1.0 + 1e-9)) ** 2 and gx * tx + gy * ty < 0.0:
                    blocked = True  # already touching m and moving into it
                    first = phi
                    event = 1
                    hit = m
                    break
                ex = x[m, 0] - x[j, 0]
                ey = x[m, 1] - x[j, 1]
                d = math.sqrt(ex * ex + ey * ey)
                if d <= 0.0 or d >= big_r + rm or d <= abs(big_r - rm):
                    continue
                base = math.atan2(ey, ex)
                half = math.acos(min(max((big_r * big_r + d * d - rm * rm) / (2.0 * big_r * d),
                                         -1.0), 1.0))
                for psi in (base - half, base + half):
                    if psi <= -math.pi:
                        psi += 2.0 * math.pi
                    elif psi > math.pi:
                        psi -= 2.0 * math.pi
                    if direction * (psi - phi) > eps and direction * (first - psi) > 0.0:
                        first = psi
                        event = 1
                        hit = m
            s = (left + r - x[j, 0]) / big_r  # walls: x_j + R cos ψ = wall
            for wall_cos in (s, (right - r - x[j, 0]) / big_r):
                if blocked:
                    break
                if -1.0 < wall_cos < 1.0:
                    psi = math.acos(wall_cos)
                    if direction * (psi - phi) > eps and direction * (first - psi) > 0.0:
                        first = psi
                        event = 2
            floor_sin = (r - x[j, 1]) / big_r  # floor: y_j + R sin ψ = r
            if -1.0 < floor_sin < 1.0 and not blocked:
                for psi in (math.asin(floor_sin), math.pi - math.asin(floor_sin)):
                    if direction * (psi - phi) > eps and direction * (first - psi) > 0.0:
                        first = psi
                        event = 2
            px = x[j, 0] + big_r * math.cos(first)
            py = x[j, 1] + big_r * math.sin(first)
            if event == 2:
                break
            if event == 0:
                py, j = _drop(px, py, r, x, rad, cells, count, top_row, pitch, cand)
                continue
            if _supports_up(px, py, x[j, 0], x[j, 1], x[hit, 0], x[hit, 1]):
                break  # a pocket on j and hit
            if py > x[hit, 1]:
                j = hit  # keep rolling, now on the disk met
            else:
                break  # wedged under the disk met: stay (rare)
        px = min(max(px, left + r), right - r)
        py = max(py, r)
        x[k, 0] = px
        x[k, 1] = py
        cx = min(max(int(px // pitch), 0), ncol - 1)
        cy = int(py // pitch)
        if cy >= n_rows:
            return x, 2
        if count[cx, cy] >= cell_capacity:
            return x, 1
        cells[cx, cy, count[cx, cy]] = k
        count[cx, cy] += 1
        top_row[cx] = max(top_row[cx], cy)
    return x, 0


def default_width(n: int, d_min: float, d_max: float) -> float:
    """m, the box width of a square pile of n disks: √n mean diameters, a multiple of d_max."""
    if d_max > d_min:
        mean_d = math.log(d_max / d_min) / (1.0 / d_min - 1.0 / d_max)  # E[d], f_N ∝ d⁻²
    else:
        mean_d = d_min
    return max(1.0, math.ceil(math.sqrt(n) * mean_d / d_max)) * d_max


def dense_packing(n: int, d_min: float, d_max: float, width: float | None = None,
                  seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A dense polydisperse packing of ``n`` disks resting on y = 0 between x = 0 and ``width``.

    Diameters are drawn uniformly by area fraction on [d_min, d_max] (SPEC §1, P(d) ∝ d⁻² by
    number) with ``numpy.random.default_rng(seed)``; ``width`` (m) defaults to a square pile,
    ≈ √n · mean diameter. No two disks overlap (up to 1e-9 relative), none crosses y = 0 or the
    walls x = 0, x = width.

    Returns:
        x: (n, 2) m, centres; r: (n,) m, radii.
    """
    if n < 1:
        raise InputError(f"dense_packing: n = {n} must be ≥ 1")
    if not (0 < d_min <= d_max and np.isfinite(d_max)):
        raise InputError(f"dense_packing: need 0 < d_min ≤ d_max, got {d_min}, {d_max}")
    rng = np.random.default_rng(seed)
    if d_max > d_min:
        # inverse CDF of f_N(d) ∝ d⁻² on [d_min, d_max]
        u = rng.random(n)
        d = 1.0 / (1.0 / d_min - u * (1.0 / d_min - 1.0 / d_max))
    else:
        d = np.full(n, float(d_min))
    pitch = float(d_max)
    width = default_width(n, d_min, d_max) if width is None else float(width)
    if width < pitch:
        raise InputError(f"dense_packing: width = {width} m is below d_max = {d_max} m")
    per_row = max(int(width // pitch), 1)
    r = 0.5 * d
    sites_x = rng.uniform(0.0, width, n)
    n_rows = int(2 * n / per_row) + 8
    capacity = int(1.5 * (pitch / d_min) ** 2 + 4 * pitch / d_min + 4)
    while True:
        x, status = _deposit(r, sites_x.astype(float), width, pitch, n_rows, capacity)
        if status == 0:
            return x, r
        if status == 1:
            capacity *= 2
        else:
            n_rows *= 2


def settled_pile(n: int, d_min: float = 0.8, d_max: float = 1.2, *, width: float | None = None,
                 seed: int = 0, mu_s: float = 0.5, mu_r: float = 0.0, sigma_a: float = 0.0,
                 wall_mu_s: float | None = None, dt: float | None = None, theta: float = 0.5,
                 solver=None, settle_steps: int = 0, density: float = 2600.0,
                 gravity=DOWNWARD_GRAVITY):
    """A :class:`~slidesim.simulation.Simulation` of a :func:`dense_packing` in a box.

    The box is three lines: ``floor`` (y = 0), ``left`` (x = 0) and ``right`` (x = width), as
    tall as twice the pile; their normals point into the box, so ``line_resultant("floor")
    .normal`` is the vertical load on the floor (the pile's weight when static). The disks
    are in the domain ``grains`` (μ_s, μ_r, σ_a); the walls have ``wall_mu_s`` (default μ_s).
    ``dt`` defaults to d_min / 200 s; the pile then settles for ``settle_steps`` steps.
    """
    from slidesim.simulation import Simulation, SolverSettings

    x, r = dense_packing(n, d_min, d_max, width=width, seed=seed)
    w = float(width) if width is not None else default_width(n, d_min, d_max)
    height = 2.0 * float((x[:, 1] + r).max()) + d_max
    sim = Simulation(dt=dt if dt is not None else d_min / 200.0, theta=theta,
                     solver=solver or SolverSettings(), gravity=gravity)
    sim.add_domain("grains", mu_s=mu_s, mu_r=mu_r, sigma_a=sigma_a)
    walls = {"floor": [(0.0, 0.0), (w, 0.0)], "left": [(0.0, height), (0.0, 0.0)],
             "right": [(w, 0.0), (w, height)]}
    for name, points in walls.items():
        sim.add_line(name, points)
        sim.set_interaction("grains", name, mu_s=mu_s if wall_mu_s is None else wall_mu_s,
                            mu_r=mu_r)
    sim.add_disks("grains", x=x, r=r, density=density)
    if sigma_a > 0:
        sim.create_bonds()
    if settle_steps:
        sim.run(steps=settle_steps)
    return sim
