"""A rising water table: pore-pressure force on the submerged disks (SPEC §6, thesis 5.2.3, 5.3.4).

The pore pressure is superposed on the granular model (5.7): each submerged disk gets
F_p = −V ∇p at its centre, V = π r² (1 m slice; or its part below the table, see below). The
pressure field is that of a table with seepage parallel to it ("locally parallel seepage"):

    p = γ_w cos α · d,     ∇p = −γ_w cos α · n,     F_p = V γ_w cos α · n          (5.8, 5.9)

with n the upward unit normal of the table, α its dip and d the depth of the point below the
table measured normal to it. For a table parallel to the bedding α = θ, the dip of the rupture
surface, and F_p = V γ_w cos θ normal to the bedding (5.9, fig. 5.9); for a horizontal table it
is Archimedes' V γ_w upwards.

How much of a disk counts (``buoyancy``, case key ``triggers.water_table.buoyancy``):

- ``"centre"`` (the default): a disk is *submerged* when its centre is below the table (d > 0)
  and the whole V = π r² counts; the force jumps from 0 to V γ_w cos α as the centre crosses the
  table. (The thesis, 5.7, applies −V ∇p to each "immersed" particle without saying how a partly
  immersed one counts.)
- ``"area"``: the disk's area below the table counts, A_sub = the circular segment cut by the
  table (:func:`submerged_area`); with d the signed depth of the centre normal to the table,

      A_sub = r² acos(−d/r) + d √(r² − d²)    for |d| < r,   0 for d ≤ −r,   π r² for d ≥ r,

  so the force F_p = A_sub γ_w cos α n grows continuously from 0 (table touching the disk's
  bottom) to V γ_w cos α (table at its top). A disk is *submerged* as soon as part of it is below
  the table (d > −r). The pressure on a circle acts through its centre: no torque. For a
  :class:`PolylineTable` d is the depth normal to the segment under the centre (d = D cos α_s):
  exact while the disk's cut chord lies over that segment; within r of a kink the chord crosses
  onto the next segment and A_sub is that of the centre's segment extended (an approximation of
  order r² |Δα|).

A disk's force is *switched off*, irreversibly, once its displacement since the trigger start
(``sim.displacement()``, measured from ``sim.mark_reference()``, which the runner calls when the
trigger starts) exceeds D_c: dynamic, dilatant flow is treated as dry (5.2.3). The switch-off is
the same in both modes.

Geometry of the table (height h(t) given by a schedule, see :class:`HeightSchedule`, in
:mod:`slidesim.loads.water_schedule`):

- :class:`PlaneTable`: a straight table through an anchor point with a dip; at height h it is the
  line at distance h (measured normal to it) above the anchor. ``parallel_to(line)`` makes it
  parallel to the bedding: direction of the chord of the line (first to last point), anchored at
  the line's lower end, so h is the height above the rupture surface measured normal to it.
- :class:`PolylineTable`: a trace y₀(x) (points with increasing x) raised vertically by h; each
  segment of the trace has its own dip α_s and the pressure uses the vertical depth D:
  p = γ_w cos² α_s · D (= γ_w cos α_s · d with d = D cos α_s normal to the segment). Beyond the
  ends the end segments are extended.

The pore-pressure resultant on a line (thesis: U_SR, fig. 5.11) is U = ∫ p dl over the line's
submerged part (p > 0), computed exactly (p is piecewise linear along a segment).

The trigger that installs this load from a case (``triggers.water_table``: its checks, output
mask and end time) is :mod:`slidesim.loads.water_trigger`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slidesim.errors import InputError
from slidesim.loads.water_schedule import (  # noqa: F401  (the schedules are re-exported)
    HeightSchedule, StepwiseSchedule, TableSchedule, schedule_from_spec)

GAMMA_W = 9810.0
"""Unit weight of water γ_w, N/m³ (thesis 5.3.4)."""

BUOYANCY_MODES = ("centre", "area")
"""How much of a disk carries pore pressure: its whole area once its centre is below the table,
or its area below the table (the case key ``triggers.water_table.buoyancy``)."""


def submerged_area(depth: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(k,) m², area of each disk below a straight table (the circular segment it cuts).

    ``depth``: (k,) m, signed depth of the centre below the table, normal to it (negative
    above); ``r``: (k,) m. A = r² acos(−d/r) + d √(r² − d²) for |d| < r (∫ 2√(r² − s²) ds from
    s = −r to d), clipped to 0 above (d ≤ −r) and π r² below (d ≥ r).
    """
    r = np.asarray(r, float)
    q = np.clip(np.asarray(depth, float) / r, -1.0, 1.0)
    return r * r * (np.arccos(-q) + q * np.sqrt(1.0 - q * q))


# --------------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class PlaneTable:
    """A straight table: through ``anchor`` (m) at height 0, dipping ``dip_deg`` (positive when
    it descends towards +x); the height is measured normal to it."""

    anchor: tuple[float, float]
    dip_deg: float

    @classmethod
    def parallel_to(cls, points) -> "PlaneTable":
        """Parallel to the chord of a polyline (the bedding), through its lower end."""
        pts = np.asarray(points, float)
        a, b = pts[0], pts[-1]
        d = b - a
        if d[0] < 0:
            d = -d
        dip = math.degrees(math.atan2(-d[1], d[0]))
        low = a if a[1] <= b[1] else b
        return cls((float(low[0]), float(low[1])), dip)

    @property
    def normal(self) -> np.ndarray:
        """(2,) upward unit normal n."""
        a = math.radians(self.dip_deg)
        return np.array([math.sin(a), math.cos(a)])

    def depth(self, points: np.ndarray, h: float) -> np.ndarray:
        """(k,) m, depth below the table measured normal to it (negative above)."""
        return h - (np.asarray(points, float) - np.asarray(self.anchor)) @ self.normal

    def pressure(self, points: np.ndarray, h: float, gamma_w: float) -> np.ndarray:
        """(k,) N/m², p = γ_w cos α d, 0 above the table."""
        return gamma_w * math.cos(math.radians(self.dip_deg)) * np.maximum(self.depth(points, h), 0.0)

    def force_per_volume(self, points: np.ndarray, gamma_w: float) -> np.ndarray:
        """(k, 2) N/m³, −∇p = γ_w cos α n (the same everywhere below the table)."""
        f = gamma_w * math.cos(math.radians(self.dip_deg)) * self.normal
        return np.broadcast_to(f, (len(points), 2))

    def kinks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Parameters in (0, 1) along a → b where p stops being linear (none for a plane)."""
        return np.zeros(0)


@dataclass(frozen=True)
class PolylineTable:
    """A table traced by a polyline at height 0 (x increasing), raised vertically by h."""

    points: tuple[tuple[float, float], ...]

    def __post_init__(self):
        pts = np.asarray(self.points, float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise InputError("water table polyline: give ≥ 2 (x, y) points")
        if np.any(np.diff(pts[:, 0]) <= 0):
            raise InputError("water table polyline: x must increase strictly along it")

    def _segment(self, x: np.ndarray) -> np.ndarray:
        xs = np.asarray(self.points, float)[:, 0]
        return np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(xs) - 2)

    def _slope(self, s: np.ndarray):
        pts = np.asarray(self.points, float)
        d = pts[s + 1] - pts[s]
        return d[:, 1] / d[:, 0]

    def vertical_depth(self, points: np.ndarray, h: float) -> np.ndarray:
        pts = np.asarray(points, float).reshape(-1, 2)
        s = self._segment(pts[:, 0])
        trace = np.asarray(self.points, float)
        y0 = trace[s, 1] + self._slope(s) * (pts[:, 0] - trace[s, 0])
        return y0 + h - pts[:, 1]

    def depth(self, points: np.ndarray, h: float) -> np.ndarray:
        """(k,) m, depth below the table normal to the local segment: D cos α_s."""
        pts = np.asarray(points, float).reshape(-1, 2)
        cos_a = 1.0 / np.sqrt(1.0 + self._slope(self._segment(pts[:, 0])) ** 2)
        return self.vertical_depth(pts, h) * cos_a

    def pressure(self, points, h, gamma_w):
        pts = np.asarray(points, float).reshape(-1, 2)
        cos2 = 1.0 / (1.0 + self._slope(self._segment(pts[:, 0])) ** 2)
        return gamma_w * cos2 * np.maximum(self.vertical_depth(pts, h), 0.0)

    def force_per_volume(self, points, gamma_w):
        pts = np.asarray(points, float).reshape(-1, 2)
        slope = self._slope(self._segment(pts[:, 0]))
        cos_a = 1.0 / np.sqrt(1.0 + slope**2)
        normal = np.column_stack([-slope * cos_a, cos_a])  # upward normal of the segment
        return gamma_w * cos_a[:, None] * normal

    def kinks(self, a, b):
        xs = np.asarray(self.points, float)[1:-1, 0]
        if b[0] == a[0]:
            return np.zeros(0)
        u = (xs - a[0]) / (b[0] - a[0])
        return np.sort(u[(u > 0) & (u < 1)])


# --------------------------------------------------------------------------------- the load
class WaterTable:
    """The water-table load: F_p = V γ_w cos α n on each active submerged disk (5.9), V the
    disk's whole area (``buoyancy="centre"``) or its area below the table (``"area"``).

    Args:
        geometry: a :class:`PlaneTable` or :class:`PolylineTable`.
        schedule: a :class:`HeightSchedule`, h (m) against the time since ``start_time``.
        start_time: s, simulation time of the trigger start (τ = t − start_time).
        d_c: m, displacement since the trigger start beyond which a disk's force is switched
            off (irreversibly); None: never.
        gamma_w: N/m³, unit weight of water.
        buoyancy: ``"centre"`` (whole disk once its centre is below the table) or ``"area"``
            (the disk's area below the table, :func:`submerged_area`).

    Outputs: :meth:`level`, :meth:`submerged`, :meth:`active` (submerged and not switched off),
    :attr:`switched_off` (per disk), :meth:`pore_pressure_resultant` (U on a line).
    """

    def __init__(self, geometry, schedule: HeightSchedule, start_time: float = 0.0,
                 d_c: float | None = 5.0, gamma_w: float = GAMMA_W, buoyancy: str = "centre"):
        if buoyancy not in BUOYANCY_MODES:
            raise InputError(f"water table: buoyancy must be one of {', '.join(BUOYANCY_MODES)}, "
                             f"not {buoyancy!r}")
        if not gamma_w > 0:
            raise InputError("water table: gamma_w must be > 0 N/m³")
        if d_c is not None and not d_c > 0:
            raise InputError("water table: d_c must be > 0 m (or None)")
        self.geometry = geometry
        self.schedule = schedule
        self.start_time = float(start_time)
        self.d_c = d_c
        self.gamma_w = float(gamma_w)
        self.buoyancy = buoyancy
        self.switched_off = np.zeros(0, bool)

    @classmethod
    def from_case(cls, case, section, start_time: float = 0.0) -> "WaterTable":
        """From a validated :class:`slidesim.case.Case` with ``triggers.water_table`` and its
        cross-section ``section`` (the reference line's points, m).

        ``start_time`` is the simulation time of the trigger start (s); the spec's ``start_s``
        delay is added to it.
        """
        spec = case.triggers.water_table
        if spec is None:
            raise InputError("the case has no triggers.water_table")
        if spec.form == "polyline":
            geometry = PolylineTable(tuple(map(tuple, spec.polyline)))
        else:
            name = spec.reference_line(case.line_roles)
            line = np.asarray(section.line(name).points, float)
            geometry = PlaneTable.parallel_to(line)
            if spec.form == "dip":
                geometry = PlaneTable(geometry.anchor, spec.dip_deg)
        return cls(geometry, schedule_from_spec(spec), start_time + spec.start_s, spec.d_c_m,
                   spec.gamma_w_n_m3, spec.buoyancy)

    # ------------------------------------------------------------------ state
    def level(self, t: float) -> float:
        """Height of the table h (m) at simulation time t."""
        return self.schedule(t - self.start_time)

    def _sync(self, n: int) -> None:
        if len(self.switched_off) != n:  # disks added since: they start switched on
            grown = np.zeros(n, bool)
            k = min(n, len(self.switched_off))
            grown[:k] = self.switched_off[:k]
            self.switched_off = grown

    def update_switch(self, sim) -> None:
        """Latch the switch-off of the disks whose displacement exceeds D_c."""
        self._sync(sim.disks.n)
        if self.d_c is not None and sim.t >= self.start_time:
            self.switched_off |= sim.displacement() > self.d_c

    def submerged(self, sim, t: float | None = None) -> np.ndarray:
        """(n,) bool, disks below the table at time t (default sim.t): their centre
        (``buoyancy="centre"``), any part of them (``"area"``: d > −r, A_sub > 0)."""
        h = self.level(sim.t if t is None else t)
        depth = self.geometry.depth(sim.disks.x, h)
        if self.buoyancy == "area":
            return depth > -sim.disks.r
        return depth > 0

    def submerged_volume(self, sim, t: float | None = None) -> np.ndarray:
        """(n,) m² (per metre of slice), the part of each disk that carries pore pressure at
        time t, switched-off disks included: π r² where the centre is below the table
        (``"centre"``), the area below the table (``"area"``); 0 elsewhere."""
        h = self.level(sim.t if t is None else t)
        depth = self.geometry.depth(sim.disks.x, h)
        r = sim.disks.r
        if self.buoyancy == "area":
            return submerged_area(depth, r)
        return np.where(depth > 0, np.pi * r * r, 0.0)

    def active(self, sim, t: float | None = None) -> np.ndarray:
        """(n,) bool, submerged disks whose force is on (displacement never exceeded D_c)."""
        self._sync(sim.disks.n)
        return self.submerged(sim, t) & ~self.switched_off

    def forces(self, sim, t: float | None = None) -> np.ndarray:
        """(n, 2) N, the pore-pressure force F_p of each disk (0 where inactive)."""
        t = sim.t if t is None else t
        on = self.active(sim, t)
        f = np.zeros((sim.disks.n, 2))
        if on.any():
            if self.buoyancy == "area":
                volume = self.submerged_volume(sim, t)[on]
            else:
                volume = np.pi * sim.disks.r[on] ** 2  # the original expression: bits unchanged
            f[on] = volume[:, None] * self.geometry.force_per_volume(sim.disks.x[on], self.gamma_w)
        return f

    def apply(self, sim, t, force, torque):
        self.schedule.update(sim, t - self.start_time)
        self.update_switch(sim)
        force += self.forces(sim, t)

    def remap(self, new_index: np.ndarray) -> None:
        """Follow a removal of disks (``new_index[old]``: new index or −1)."""
        if len(self.switched_off) == len(new_index):
            kept = self.switched_off[new_index >= 0]
            self.switched_off = np.ascontiguousarray(kept)

    # ------------------------------------------------------------------ line resultant
    def pore_pressure_resultant(self, points, t: float) -> float:
        """U = ∫ p dl (N, per metre of slice) over the submerged part of a polyline at time t."""
        pts = np.asarray(points, float)
        h = self.level(t)
        g = self.geometry
        if isinstance(g, PlaneTable):  # p linear along each segment: no kinks, plain floats
            # (a run records U of each line every step; numpy on a few points cost 10× this)
            nx, ny = (float(c) for c in g.normal)
            ax, ay = g.anchor
            factor = self.gamma_w * math.cos(math.radians(g.dip_deg))
            xy = pts.tolist()
            z = [factor * (h - ((x - ax) * nx + (y - ay) * ny)) for x, y in xy]
            total = 0.0
            for k in range(len(xy) - 1):
                length = math.hypot(xy[k + 1][0] - xy[k][0], xy[k + 1][1] - xy[k][1])
                total += length * _positive_part_mean(z[k], z[k + 1])
            return total
        total = 0.0
        for a, b in zip(pts[:-1], pts[1:]):
            u = np.concatenate([[0.0], self.geometry.kinks(a, b), [1.0]])
            length = float(np.linalg.norm(b - a))
            ends = a[None, :] + u[:, None] * (b - a)[None, :]
            # p is linear on each piece; integrate its positive part exactly
            z = self._signed_pressure(ends, h)
            for k in range(len(u) - 1):
                total += length * (u[k + 1] - u[k]) * _positive_part_mean(z[k], z[k + 1])
        return total

    def _signed_pressure(self, points, h):
        """p extended linearly above the table (negative there), for exact integration."""
        g = self.geometry
        if isinstance(g, PlaneTable):
            return self.gamma_w * math.cos(math.radians(g.dip_deg)) * g.depth(points, h)
        # polyline: within one piece the segment (hence cos² α) is fixed; evaluate inside it
        mid = points.mean(axis=0, keepdims=True)
        s = g._segment(np.array([mid[0, 0]]))
        cos2 = 1.0 / (1.0 + g._slope(s) ** 2)
        trace = np.asarray(g.points, float)
        y0 = trace[s, 1] + g._slope(s) * (points[:, 0] - trace[s, 0])
        return self.gamma_w * cos2 * (y0 + h - points[:, 1])


def _positive_part_mean(pa: float, pb: float) -> float:
    """Mean over [0, 1] of max(0, linear function from pa to pb)."""
    if pa >= 0 and pb >= 0:
        return 0.5 * (pa + pb)
    if pa <= 0 and pb <= 0:
        return 0.0
    hi = max(pa, pb)
    return 0.5 * hi * hi / (hi - min(pa, pb))


def total_force(sim, water: WaterTable | None) -> np.ndarray:
    """(2,) N, the sum of the pore-pressure forces on the active disks."""
    if water is None:
        return np.zeros(2)
    return water.forces(sim).sum(axis=0)


def line_forces(sim, water: WaterTable | None, name: str) -> dict[str, float]:
    """Effective normal N', pore-pressure resultant U and tangential T of a named line, N.

    ``normal_effective`` and ``tangential`` are the contact resultants of the last step
    (:meth:`Simulation.line_resultant`: normal positive in compression by disks on the line's
    left side, tangential along a → b); ``pore_pressure`` is U = ∫ p dl over the line's
    submerged part at the current time (0 without a water table). In the thesis
    N_SR = N'_SR + U_SR (fig. 5.11). Because the DEM applies F_p to the solid volume only, the
    decrease of N' on a slab is ν·U (ν the solid fraction); ``buoyancy_normal`` gives the
    normal component (along the line's mean left normal) of Σ F_p over all active disks.
    """
    res = sim.line_resultant(name)
    body = sim.line_index(name)
    sel = sim.segments.body == body
    a, b = sim.segments.a[sel], sim.segments.b[sel]
    points = np.vstack([a, b[-1:]])
    u = 0.0 if water is None else water.pore_pressure_resultant(points, sim.t)
    normals = sim.segments.normals()[sel]
    lengths = np.linalg.norm(b - a, axis=1)
    mean_normal = (normals * lengths[:, None]).sum(axis=0)
    mean_normal /= np.linalg.norm(mean_normal)
    buoy = float(total_force(sim, water) @ mean_normal)
    return {"normal_effective": res.normal, "pore_pressure": float(u),
            "tangential": res.tangential, "buoyancy_normal": buoy}
