"""The membranes of a biaxial test (SPEC §5, thesis 3.2.3): the thesis' column of membrane disks
(:class:`MembranePressure`) and the pressure on the sample's current outer surface
(:class:`EnvelopePressure`, found by horizontal rays; numba kernels)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np


class MembranePressure:
    """The thesis' column membrane (3.2.3): horizontal forces on the membrane disks (those
    that touched a lateral wall after the relaxation), each p × its share of the height, the
    shares being the half-distances to its neighbours in the membrane (the end disks reach
    the bottom wall and the top wall), recomputed every step from the current positions, so
    the force per unit height is exactly p.

    A membrane disk is active while it still belongs to the membrane (docs/labtests.md,
    "Membranes"); it gets no force once it has left it, i.e. when any of

    - **isolated**: it has no contact candidate at all (no body within the alert distance):
      a free disk under p × share would accelerate without bound;
    - **covered**: the horizontal line through its centre, coming from outside the sample on
      its side, meets a sample grain (not a membrane disk) first — it is no longer on the
      sample's outer surface (it slipped into the packing, or grains were squeezed out in
      front of it; a membrane disk folded in front of another, a fold of the membrane, does
      not count);
    - **behind its neighbours**: its outer edge is further in than the inner edges of both its
      neighbours in the membrane (ordered by height) — it has tunnelled into the sample.

    The tests are recomputed every step from the current state (a disk that comes back to the
    surface is active again). The shares are still computed over all membrane disks, and an
    inactive disk's share is dropped, not handed to its neighbours: handing it on gave the
    neighbours several times their share and pushed them into the sample in turn (a cascade
    that took the whole left membrane apart at μ_s = 0). While every membrane disk is active
    the forces are those of the plain column membrane, bit for bit. ``dropped_max`` is the
    largest number of inactive membrane disks in one step, ``dropped_steps`` the number of
    steps with any (the force per unit height is then below p by the dropped shares).

    At μ_s → 0 the column is not a sound membrane even so: frictionless grains flow out
    between its disks and its disks into the sample; use :class:`EnvelopePressure`."""

    def __init__(self, left: np.ndarray, right: np.ndarray, pressure, bottom: float,
                 top_of):
        self.left, self.right = np.asarray(left), np.asarray(right)
        self.pressure = pressure if callable(pressure) else (lambda t, p=float(pressure): p)
        self.bottom = float(bottom)
        self.top_of = top_of  # sim -> current y of the top wall
        self.active_left = np.ones(len(self.left), bool)
        self.active_right = np.ones(len(self.right), bool)
        self.dropped_max = 0
        self.dropped_steps = 0
        self.dropped_now = 0

    def shares(self, y: np.ndarray, top: float) -> np.ndarray:
        order = np.argsort(y)
        ys = y[order]
        mid = np.concatenate([[self.bottom], 0.5 * (ys[1:] + ys[:-1]), [top]])
        share = np.empty_like(ys)
        share[order] = np.diff(mid)
        return share

    @staticmethod
    def _active(x: np.ndarray, r: np.ndarray, idx: np.ndarray, sign: float,
                touching: np.ndarray, grain: np.ndarray) -> np.ndarray:
        """Which of the membrane disks ``idx`` still belong to the membrane (class doc);
        sign +1: left membrane (outside is −x), −1: right membrane (outside is +x)."""
        # work in a frame where outside is −x for both sides
        u = sign * x[:, 0]
        y = x[:, 1]
        active = touching[idx].copy()
        outer = u[idx] - r[idx]  # the outer edge of each membrane disk
        # covered: only a sample grain (``grain``: not a membrane disk) whose outer edge is
        # further out than the deepest membrane outer edge can block
        cand = np.flatnonzero(grain & (u - r < outer.max()))
        if len(cand):
            dy = y[idx][:, None] - y[cand][None, :]
            inside = np.abs(dy) < r[cand][None, :]
            hit = u[cand][None, :] - np.sqrt(np.maximum(r[cand][None, :] ** 2 - dy ** 2, 0.0))
            covered = np.any(inside & (hit < outer[:, None]), axis=1)
            active &= ~covered
        # behind its neighbours (by height, among the membrane disks)
        if len(idx) >= 3:
            order = np.argsort(y[idx])
            inner = (u[idx] + r[idx])[order]
            deepest_neighbour = np.maximum(np.concatenate([[-np.inf], inner[:-1]]),
                                           np.concatenate([inner[1:], [-np.inf]]))
            behind = np.empty(len(idx), bool)
            behind[order] = outer[order] > deepest_neighbour
            active &= ~behind
        return active

    def update(self, sim) -> None:
        """Recompute which membrane disks are active (every step, before the forces)."""
        from slidesim.state import DISK_DISK

        n = sim.disks.n
        touching = np.zeros(n, bool)
        c = sim.contacts
        if c.n:
            touching[c.i] = True
            touching[c.j[c.kind == DISK_DISK]] = True
        x, r = sim.disks.x, sim.disks.r
        grain = np.ones(n, bool)
        grain[self.left] = False
        grain[self.right] = False
        self.active_left = self._active(x, r, self.left, 1.0, touching, grain)
        self.active_right = self._active(x, r, self.right, -1.0, touching, grain)
        self.dropped_now = int((~self.active_left).sum() + (~self.active_right).sum())
        if self.dropped_now:
            self.dropped_steps += 1
            self.dropped_max = max(self.dropped_max, self.dropped_now)

    def members(self, sim=None):
        """(left, right) indices of the active membrane disks."""
        return self.left[self.active_left], self.right[self.active_right]

    def apply(self, sim, t, force, torque):
        self.update(sim)
        top = self.top_of(sim)
        for idx, active, sign in ((self.left, self.active_left, 1.0),
                                  (self.right, self.active_right, -1.0)):
            share = self.shares(sim.disks.x[idx, 1], top)
            force[idx[active], 0] += sign * self.pressure(t) * share[active]


@nb.njit(cache=True)
def _first_hits(x, r, y0, y1, spacing, sign, touching, probe):
    """A probe disk of radius ``probe`` slid horizontally at heights y0 + (k + ½) spacing,
    k = 0 … m − 1, from outside the sample (from −x for sign = +1, from +x for sign = −1):
    for each height the first disk with ``touching`` true it meets (−1: none) and the probe
    centre's position there, as sign·x (probe = 0: plain rays)."""
    m = max(int(math.ceil((y1 - y0) / spacing)), 1)
    best = np.full(m, np.inf)
    who = np.full(m, -1, np.int64)
    for i in range(x.shape[0]):
        if not touching[i]:
            continue
        u = sign * x[i, 0]
        reach = r[i] + probe
        lo = max(int(math.ceil((x[i, 1] - reach - y0) / spacing - 0.5)), 0)
        hi = min(int(math.floor((x[i, 1] + reach - y0) / spacing - 0.5)), m - 1)
        for k in range(lo, hi + 1):
            dy = y0 + (k + 0.5) * spacing - x[i, 1]
            h = reach * reach - dy * dy
            if h < 0.0:
                continue
            hit = u - math.sqrt(h)
            if hit < best[k]:
                best[k] = hit
                who[k] = i
    return best, who


@nb.njit(cache=True)
def _envelope_forces(x, r, y0, spacing, who, probe, sign, out):
    """Add to ``out`` (n, 2) the force per unit pressure of one side: −∂A/∂x_i, A the area
    enclosed by the probe-centre curve (each height cell owned by the disk hit first there,
    ``who``): horizontal part ``spacing`` per cell, inwards; vertical part the exact integral
    over the cell of ∂hit/∂y_i, i.e. w(y_top) − w(y_bottom) with w the half-chord
    √((r + probe)² − (y − y_i)²) (a cell-centre value would blow up at grazing rays)."""
    for k in range(who.shape[0]):
        i = who[k]
        if i < 0:
            continue
        reach2 = (r[i] + probe) ** 2
        lo = y0 + k * spacing - x[i, 1]
        hi = lo + spacing
        w_lo = math.sqrt(max(reach2 - lo * lo, 0.0))
        w_hi = math.sqrt(max(reach2 - hi * hi, 0.0))
        out[i, 0] += sign * spacing
        out[i, 1] += w_hi - w_lo


class EnvelopePressure:
    """The confining pressure on the sample's current outer surface ("envelope membrane"):
    horizontal rays every ``spacing`` (default ¼ of the smallest radius) between the bottom
    and the top wall come from each side; the first disk a ray meets takes p × spacing of
    horizontal force, inwards. Each disk thus gets p × its exposed height on that side —
    the horizontal resultant of a uniform pressure on a flexible, frictionless membrane
    wrapped around the sample (the vertical components are left out, as in the column
    membrane) — and the force per unit height is exactly p wherever the rays meet the
    sample. Only disks in contact are loaded (a contact candidate with a gap below
    ``contact_gap``, default 0.1 × the smallest radius): the rays pass through a disk in
    flight (a grain that has left the sample, or one crossing a void that opened in it),
    which would otherwise be accelerated without bound, as in the column membrane. The
    loaded disks are recomputed every step: a grain pushed out of the surface is pushed
    back while it touches the sample, a disk that sinks into the packing (covered by others)
    is no longer loaded, and no disk carries more than p × its diameter.
    ``width`` is the mean over the rays of the distance between the two sides."""

    def __init__(self, pressure, bottom: float, top_of, spacing: float, contact_gap: float,
                 probe: float = 0.0):
        self.pressure = pressure if callable(pressure) else (lambda t, p=float(pressure): p)
        self.bottom = float(bottom)
        self.top_of = top_of
        self.spacing = float(spacing)
        self.contact_gap = float(contact_gap)
        self.probe = float(probe)

    def touching(self, sim) -> np.ndarray:
        from slidesim.state import DISK_DISK

        touching = np.zeros(sim.disks.n, bool)
        c = sim.contacts
        if c.n:
            close = c.gap <= self.contact_gap
            touching[c.i[close]] = True
            touching[c.j[close & (c.kind == DISK_DISK)]] = True
        return touching

    def hits(self, sim):
        top = self.top_of(sim)
        x, r = sim.disks.x, sim.disks.r
        touching = self.touching(sim)
        return (_first_hits(x, r, self.bottom, top, self.spacing, 1.0, touching, self.probe),
                _first_hits(x, r, self.bottom, top, self.spacing, -1.0, touching, self.probe))

    def width(self, sim) -> float:
        (bl, wl), (br, wr) = self.hits(sim)
        both = (wl >= 0) & (wr >= 0)
        return float(np.mean(-br[both] - bl[both])) - 2.0 * self.probe

    def members(self, sim):
        """(left, right) indices of the disks loaded now."""
        (_, wl), (_, wr) = self.hits(sim)
        return np.unique(wl[wl >= 0]), np.unique(wr[wr >= 0])

    def apply(self, sim, t, force, torque):
        unit = np.zeros((sim.disks.n, 2))
        x, r = sim.disks.x, sim.disks.r
        for (_, who), sign in zip(self.hits(sim), (1.0, -1.0)):
            _envelope_forces(x, r, self.bottom, self.spacing, who, self.probe, sign, unit)
        force += self.pressure(t) * unit
