"""Dense disordered samples for the laboratory tests (SPEC §4, thesis 3.2.2).

Two stages:

1. :func:`deposit_lowest` — geometric deposition: disks are placed one by one, each at the
   lowest position (least potential energy) where it touches two already placed disks, a disk
   and a wall, or the floor, inside a box of given width. Dense, not in equilibrium.
2. :func:`relax` — frictionless relaxation without gravity under a small confining load on a
   force-driven top wall (and right wall), until the kinetic energy has decayed. The thesis gets
   ν ≈ 0.84, Z ≈ 3.9 this way.

Diameters are drawn "uniform by volume fraction" on [d_min, d_max] (SPEC §1): the number density
is ∝ d⁻², sampled by inverse CDF in :class:`~slidesim.scene.sizes.UniformByVolume`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from slidesim.scene.relax.criterion import SAMPLE, RelaxationReport
from slidesim.scene.sizes import UniformByVolume


def mean_diameter(d_min: float, d_max: float) -> float:
    """⟨d⟩ by number of :class:`~slidesim.scene.sizes.UniformByVolume`, m."""
    return UniformByVolume(d_min, d_max).mean_diameter_by_number()


# ----------------------------------------------------------------------- geometric deposition
@nb.njit(cache=True)
def _fits(px, py, pr, x, y, r, head, nxt, cell, ncx, ncy, x0, x1, y0):
    if px - pr < x0 - 1e-9 or px + pr > x1 + 1e-9 or py - pr < y0 - 1e-9:
        return False
    cx = int((px - x0) / cell)
    cy = int((py - y0) / cell)
    for gx in range(max(cx - 1, 0), min(cx + 2, ncx)):
        for gy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            k = head[gx, gy]
            while k >= 0:
                dx = px - x[k]
                dy = py - y[k]
                lim = pr + r[k] - 1e-9 * (pr + r[k])
                if dx * dx + dy * dy < lim * lim:
                    return False
                k = nxt[k]
    return True


@nb.njit(cache=True)
def _deposit(radii, x0, x1, y0, cell, ncy):
    n = len(radii)
    ncx = max(int((x1 - x0) / cell) + 1, 1)
    head = np.full((ncx, ncy), -1, np.int64)
    nxt = np.full(n, -1, np.int64)
    x = np.zeros(n)
    y = np.zeros(n)
    r = np.zeros(n)
    for m in range(n):
        pr = radii[m]
        best_y = np.inf
        best_x = 0.0
        # floor against the walls
        for px in (x0 + pr, x1 - pr):
            py = y0 + pr
            if py < best_y and _fits(px, py, pr, x, y, r, head, nxt, cell, ncx, ncy, x0, x1, y0):
                best_y, best_x = py, px
        for i in range(m):
            reach = r[i] + pr
            # floor touching disk i
            dy = y0 + pr - y[i]
            if abs(dy) < reach:
                h = math.sqrt(reach * reach - dy * dy)
                for px in (x[i] - h, x[i] + h):
                    py = y0 + pr
                    if py < best_y and _fits(px, py, pr, x, y, r, head, nxt, cell, ncx, ncy, x0, x1, y0):
                        best_y, best_x = py, px
            # a wall touching disk i
            for px in (x0 + pr, x1 - pr):
                dx = px - x[i]
                if abs(dx) < reach:
                    py = y[i] + math.sqrt(reach * reach - dx * dx)
                    if py < best_y and _fits(px, py, pr, x, y, r, head, nxt, cell, ncx, ncy, x0, x1, y0):
                        best_y, best_x = py, px
            # two disks i, j: upper intersection of the circles of radii r_i + r, r_j + r
            cx = int((x[i] - x0) / cell)
            cy = int((y[i] - y0) / cell)
            for gx in range(max(cx - 2, 0), min(cx + 3, ncx)):
                for gy in range(max(cy - 2, 0), min(cy + 3, ncy)):
                    j = head[gx, gy]
                    while j >= 0:
                        if j > i:
                            ri = reach
                            rj = r[j] + pr
                            dx = x[j] - x[i]
                            dy = y[j] - y[i]
                            d2 = dx * dx + dy * dy
                            dist = math.sqrt(d2)
                            if dist < ri + rj and dist > abs(ri - rj) and dist > 0:
                                a = (ri * ri - rj * rj + d2) / (2 * dist)
                                hh = ri * ri - a * a
                                if hh > 0:
                                    h = math.sqrt(hh)
                                    mx = x[i] + a * dx / dist
                                    my = y[i] + a * dy / dist
                                    # the two intersections; take both, the fit test decides
                                    for s in (1.0, -1.0):
                                        px = mx - s * h * dy / dist
                                        py = my + s * h * dx / dist
                                        if py < best_y and _fits(px, py, pr, x, y, r, head, nxt,
                                                                 cell, ncx, ncy, x0, x1, y0):
                                            best_y, best_x = py, px
                        j = nxt[j]
        x[m] = best_x
        y[m] = best_y
        r[m] = pr
        gx = int((best_x - x0) / cell)
        gy = min(int((best_y - y0) / cell), ncy - 1)
        nxt[m] = head[gx, gy]
        head[gx, gy] = m
    return x, y


def deposit_lowest(diameters: np.ndarray, width: float, x0: float = 0.0,
                   y0: float = 0.0) -> np.ndarray:
    """Geometric "lowest position" deposition (thesis fig. 3.3) in a box [x0, x0 + width] above
    the floor y = y0; the disks are placed in the order given. Returns (n, 2) centres, m."""
    radii = 0.5 * np.asarray(diameters, float)
    if 2 * radii.max() > width:
        raise ValueError("deposit_lowest: the box is narrower than the largest disk")
    cell = 2.0 * float(radii.max())
    height = 2.0 * np.sum(np.pi * radii**2) / width / 0.5 + 4 * cell  # generous bound
    ncy = int(height / cell) + 2
    x, y = _deposit(radii, float(x0), float(x0 + width), float(y0), cell, ncy)
    if not np.all(np.isfinite(y)):
        raise RuntimeError("deposit_lowest: a disk found no position (grid too small)")
    return np.column_stack([x, y])


# --------------------------------------------------------------------------------- relaxation
RELAX_PRESSURE = 4e6
"""N/m, default relaxation pressure. Frictionless rigid disks have no pressure scale: the
relaxed geometry does not depend on it, only the time scale ⟨d⟩√(ρ/p) does, so a high pressure
relaxes in fewer steps (the sample is then tested at any p)."""


@dataclass
class Sample:
    """A relaxed sample in a box: centres x (n, 2) m, radii r (n,) m, the box
    (x0, x1, y0, y1) m at the end of the relaxation, its solid fraction ν and mean
    coordination Z (contacts with a nonzero normal force, walls included), and the
    :class:`~slidesim.scene.relax.criterion.RelaxationReport` of its relaxation (under the
    criterion ``"sample"``)."""

    x: np.ndarray
    r: np.ndarray
    box: tuple[float, float, float, float]
    solid_fraction: float
    coordination: float
    relax_time_s: float
    report: RelaxationReport | None = None


def nonrattler_coordination(sim, min_contacts: int = 3) -> tuple[float, float]:
    """(Z of the non-rattlers, rattler fraction): disks with fewer than ``min_contacts``
    force-bearing contacts are removed iteratively (a wall contact counts for its disk)."""
    from slidesim.analysis.stress import contact_geometry
    from slidesim.state import DISK_DISK

    g = contact_geometry(sim)
    n = sim.disks.n
    dd = g.kind == DISK_DISK
    j = np.where(dd, g.j, 0)
    alive = np.ones(n, bool)
    while True:
        keep = alive[g.i] & (~dd | alive[j])
        count = np.bincount(g.i[keep], minlength=n) + np.bincount(j[keep & dd], minlength=n)
        new = alive & (count >= min_contacts)
        if np.array_equal(new, alive):
            break
        alive = new
    keep = alive[g.i] & (~dd | alive[j])
    if not alive.any():
        return float("nan"), 1.0
    z = (2 * np.count_nonzero(keep & dd) + np.count_nonzero(keep & ~dd)) / alive.sum()
    return float(z), float(1.0 - alive.mean())


def make_sample(n: int, aspect: float = 2.0, d_min: float = 1.0, d_max: float = 4.0,
                seed: int = 0, pressure: float = RELAX_PRESSURE, density: float = 2600.0,
                dt: float | None = None, max_time: float | None = None, tolerance: float = 1e-3,
                damping_time: float | None = None, damped_time: float | None = None,
                window: float | None = None,
                wall_balance_tol: float = 0.05, solid_fraction_drift_tol: float = 1e-3,
                kinetic_tol: float = 1e-4, periodic: bool = False) -> Sample:
    """Deposit ``n`` disks in a box of height ≈ ``aspect`` × width, then relax them frictionless
    under ``pressure`` (N/m) on a force-driven top wall (and, unless ``periodic``, a
    force-driven right wall), zero gravity (thesis 3.2.2).

    Two stages: (1) ``damped_time`` s with a global viscous damping of time constant
    ``damping_time`` s (disk and wall velocities × e^(−Δt/τ) after each step: the packing
    compacts without the slow collective sloshing of an undamped frictionless sample); (2) plain
    NSCD until the static criterion has held over ``window`` s, or ``max_time`` s in all: at every
    recorded point of the window the wall loads balance the applied pressure within
    ``wall_balance_tol`` (|F_contact/F_applied − 1|), the solid fraction drifts by less than
    ``solid_fraction_drift_tol`` over the window, and the kinetic energy per disk stays below
    ``kinetic_tol`` × p⟨d⟩² (p⟨d⟩² is the work of the confining load over one diameter). The
    outcome is :attr:`Sample.report` (a ``RelaxationReport`` under the criterion ``"sample"``).
    With ``periodic`` the box is periodic in x (for simple shear).

    Times left at None are set in units of T = ⟨d⟩√(ρ/p) (thesis 3.7): dt = 0.1 T,
    damping_time = T, damped_time = 60 T, window = 10 T, max_time = 170 T.
    """
    import time as _time

    from slidesim.analysis.networks import coordination_number
    from slidesim.simulation import Simulation, SolverSettings

    wall_start = _time.perf_counter()
    unit = mean_diameter(d_min, d_max) * math.sqrt(density / pressure)
    dt = 0.1 * unit if dt is None else dt
    damping_time = unit if damping_time is None else damping_time
    damped_time = 60 * unit if damped_time is None else damped_time
    window = 10 * unit if window is None else window
    max_time = 170 * unit if max_time is None else max_time
    rng = np.random.default_rng(seed)
    d = UniformByVolume(d_min, d_max).sample(n, rng)
    area = float(np.sum(0.25 * np.pi * d**2))
    width = math.sqrt(area / 0.8 / aspect)
    x = deposit_lowest(d, width)
    r = 0.5 * d
    top = float(np.max(x[:, 1] + r))
    sim = Simulation(dt=dt, gravity=None, solver=SolverSettings(tolerance=tolerance, max_sweeps=200),
                     periodic_x=(0.0, width) if periodic else None)
    sim.add_domain("grains", mu_s=0.0, mu_r=0.0)
    pad = 2 * d_max
    sim.add_line("bottom", [(-pad, 0.0), (width + pad, 0.0)], mu_s=0.0)
    sim.add_line("top", [(width + pad, top), (-pad, top)], mu_s=0.0)
    sim.set_interaction("grains", "bottom", mu_s=0.0)
    sim.set_interaction("grains", "top", mu_s=0.0)
    wall_mass = float(np.sum(density * np.pi * r**2)) / 20.0
    if not periodic:
        sim.add_line("left", [(0.0, top + pad), (0.0, -pad)], mu_s=0.0)
        sim.add_line("right", [(width, -pad), (width, top + pad)], mu_s=0.0)
        sim.set_interaction("grains", "left", mu_s=0.0)
        sim.set_interaction("grains", "right", mu_s=0.0)
    # the right wall's force follows the current height (p per unit height)
    sim.drive_line("top", force=(0.0, -pressure * width), mass=wall_mass, free_axes=(False, True))
    if not periodic:
        sim.drive_line("right", force=lambda t: (-pressure * _wall(sim, "top", 1), 0.0),
                       mass=wall_mass, free_axes=(True, False))
    sim.add_disks("grains", x=x, r=r, density=density)
    disk_area = float(np.sum(np.pi * r**2))
    ke_scale = pressure * mean_diameter(d_min, d_max) ** 2 * n

    def box_now():
        x_right = width if periodic else _wall(sim, "right", 0)
        return (0.0, x_right, 0.0, _wall(sim, "top", 1))

    # 1. damped compaction
    factor = math.exp(-dt / damping_time) if damping_time > 0 else 1.0

    def damp(s):
        s.disks.v *= factor
        s.lines.v *= factor

    sim.run(duration=damped_time, callback=damp)
    # 2. plain NSCD until the static criterion holds over the window
    every = max(1, int(round(window / dt / 10)))
    need = max(3, int(round(window / dt / every)))
    hist = []

    block = []

    def measure(s):
        # the wall force of one rigid-contact step fluctuates: average it over the block
        block.append((s.line_resultant("top").force[1],
                      0.0 if periodic else s.line_resultant("right").force[0]))
        if len(block) < every:
            return
        f_top, f_right = np.mean(block, axis=0)
        block.clear()
        x0, x1, y0, y1 = box_now()
        balance = [abs(f_top / (pressure * (x1 - x0)) - 1.0)]
        if not periodic:
            balance.append(abs(f_right / (pressure * (y1 - y0)) - 1.0))
        hist.append((max(balance), disk_area / ((x1 - x0) * (y1 - y0)),
                     s.kinetic_energy() / ke_scale, coordination_number(s)))

    def static(s):
        if block or len(hist) < need:
            return False
        w = np.array(hist[-need:])
        return bool(np.all(w[:, 0] < wall_balance_tol) and np.ptp(w[:, 1]) < solid_fraction_drift_tol
                    and np.all(w[:, 2] < kinetic_tol))

    remaining = max(max_time - sim.t, every * dt)
    sim.run(duration=remaining, callback=measure, every=1, until=static)
    reached = static(sim)
    w = np.array(hist[-need:])
    box = box_now()
    solid = float(disk_area / ((box[1] - box[0]) * (box[3] - box[2])))
    z_nr, rattlers = nonrattler_coordination(sim)
    report = RelaxationReport(
        criterion_name=SAMPLE, reached=reached, damped_time_s=float(damped_time),
        window_s=float(window), time_s=float(sim.t), wall_balance=float(w[:, 0].max()),
        solid_fraction_drift=float(np.ptp(w[:, 1])), kinetic_energy_ratio=float(w[:, 2].max()),
        coordination=float(w[:, 3].mean()), coordination_nonrattler=z_nr,
        rattler_fraction=rattlers, steps=int(sim.n_steps),
        nonconverged_steps=int(sim.nonconverged_steps),
        wall_time_s=_time.perf_counter() - wall_start,
        criterion={"wall_balance_tol": wall_balance_tol,
                   "solid_fraction_drift_tol": solid_fraction_drift_tol,
                   "kinetic_tol": kinetic_tol, "window_s": window, "pressure_pa": pressure,
                   "dt_s": dt, "tolerance": tolerance, "damping_time_s": damping_time})
    if not reached:
        import warnings

        warnings.warn(f"make_sample: static criterion not reached in {max_time} s (wall balance "
                      f"{report.wall_balance:.3g}, ν drift {report.solid_fraction_drift:.2g}, "
                      f"KE ratio {report.kinetic_energy_ratio:.2g})", RuntimeWarning, stacklevel=2)
    return Sample(sim.disks.x.copy(), sim.disks.r.copy(), box, solid, report.coordination,
                  sim.t, report)


def _wall(sim, name: str, axis: int) -> float:
    """Current coordinate (x: axis 0, y: axis 1) of a straight axis-aligned wall."""
    return float(sim.segments.a[sim.segments.body == sim.line_index(name)][0, axis])
