"""Biaxial compression with particle membranes (SPEC §5, thesis 3.2.3).

Protocol: the relaxed sample (:mod:`slidesim.labtests.sample`) loses its lateral walls; the disks
touching them become two membranes, each membrane disk pushed horizontally by p × its share of
the sample height (so the force per unit height is p); the bottom wall is fixed, the top wall is
first pressure-controlled (force p·L₀) until the sample is at rest, then driven down at a speed
ramped linearly from 0 to v_max. Walls are frictionless, gravity is zero. Bonds are created
(``sim.create_bonds``) on the relaxed sample before the confinement.

Measured (3.1–3.5): σ1 = F_v/⟨L⟩, σ2 = p, ε1 = −(H − H₀)/H₀, ε2 = −(⟨L⟩ − L₀)/L₀,
ε_q = ε1 − ε2, ε_p = ε1 + ε2 (dilatant when ε_p < 0), q = σ1 − σ2; peak and residual q; the
dilatancy angle ψ = asin(−dε_p/dε_q) around the peak (positive when dilatant); the inertial
number I = γ̇ ⟨d⟩/√(p/ρ) with γ̇ = v/(10⟨d⟩ sin 60°) (3.9).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import asdict, dataclass, field

import numba as nb
import numpy as np

from slidesim.io.atomic import write_text
from slidesim.io.finite_json import finite
from slidesim.labtests.mohr_coulomb import (
    Envelope,
    envelope_line,
    fit_envelope,
)
from slidesim.labtests.sample import Sample

log = logging.getLogger(__name__)

I_WARN = 1e-2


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


@dataclass
class BiaxialSettings:
    """The (reduced) protocol. dt s; tolerance, max_sweeps, symmetric, relaxation, measure:
    the Gauss–Seidel settings (:class:`~slidesim.simulation.SolverSettings`; with measure
    "max_velocity_change" the tolerance is a fraction of the top wall's speed v_max, the same
    at every pressure); v_max m/s (None: from
    ``inertial_target``, v = I √(p/ρ) · 10 sin 60°, capped so that v dt ≤ ``max_step_travel``);
    ramp_time s; strain_max: stop at this ε1; confine_time s: the pressure-controlled phase
    (the pressure ramps up over its first half); sample_every: steps between recorded points
    (the wall force is averaged over them); smooth_points: the running mean of q over this
    many recorded points in which the peak is searched; peak_window: None (default) searches
    the whole curve, a number restricts the search to ε_q ≤ peak_window;
    dt_reference_pressure N/m: dt, confine_time and ramp_time are given at this pressure and
    scaled by √(p_ref/p) at any other (None: used as given); membrane: "envelope" (default:
    the pressure on the sample's current outer surface, :class:`EnvelopePressure`) or
    "column" (the thesis': the disks that touched the lateral walls,
    :class:`MembranePressure`; it fails at μ_s → 0, docs/labtests.md "Membranes");
    ray_spacing: the envelope's height cells as a fraction of the smallest radius;
    probe_radius: the envelope probe's radius as a fraction of the largest radius (the
    membrane does not enter openings narrower than the probe)."""

    dt: float = 5e-3
    tolerance: float = 1e-3
    max_sweeps: int = 200
    symmetric: bool = False
    relaxation: float = 1.0
    measure: str = "mean_impulse_change"
    v_max: float | None = None
    inertial_target: float = 4e-3
    ramp_time: float = 1.0
    strain_max: float = 0.10
    confine_time: float = 1.0
    sample_every: int = 10
    peak_window: float | None = None
    smooth_points: int = 9
    dt_reference_pressure: float | None = 1e6
    max_step_travel: float = 0.01
    density: float = 2600.0
    membrane: str = "envelope"
    ray_spacing: float = 0.25
    probe_radius: float = 1.0

    def __post_init__(self):
        if self.membrane not in ("column", "envelope"):
            from slidesim.errors import InputError

            raise InputError(f"biaxial membrane = {self.membrane!r}: use 'column' or 'envelope'")


@dataclass
class BiaxialResult:
    """Curves (arrays over the recorded points) and the scalar results of one test."""

    pressure: float
    t: np.ndarray
    eps_1: np.ndarray
    eps_2: np.ndarray
    eps_q: np.ndarray
    eps_p: np.ndarray
    sigma_1: np.ndarray
    q: np.ndarray
    q_peak: float
    q_residual: float
    sigma1_peak: float
    sigma1_residual: float
    eps_q_peak: float
    dilatancy_deg: float
    inertial_number: float
    v_max: float
    n_bonds: int
    n_bonds_end: int
    n_disks: int
    n_steps: int
    nonconverged_steps: int
    wall_time_s: float
    dt: float = float("nan")
    retries: int = 0
    membrane: str = "column"
    membrane_disks: int = 0
    membrane_dropped_max: int = 0
    membrane_dropped_end: int = 0
    membrane_dropped_steps: int = 0
    sweeps_mean: float = float("nan")
    sweeps_at_cap: int = 0
    residual_median: float = float("nan")
    positions: np.ndarray = field(repr=False, default=None)
    radii: np.ndarray = field(repr=False, default=None)


def running_mean(values: np.ndarray, points: int) -> np.ndarray:
    """Centred running mean over ``points`` samples (shrinking windows at both ends)."""
    values = np.asarray(values, float)
    half = max(int(points), 1) // 2
    csum = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(len(values))
    lo, hi = np.maximum(idx - half, 0), np.minimum(idx + half + 1, len(values))
    return (csum[hi] - csum[lo]) / (hi - lo)


def find_peak(q: np.ndarray, eps_q: np.ndarray, smooth_points: int,
              peak_window: float | None = None) -> tuple[int, float]:
    """The peak of a deviator curve: (index, value N/m) of the largest q of a centred running
    mean over ``smooth_points`` recorded points (the wall force fluctuates from block to
    block). Searched over the whole curve, or over ε_q ≤ ``peak_window`` (at least the first
    four points), but not over the last half window: there the mean has fewer points, its
    noise is larger and the largest of noisier values is biased high (a test stopped while q
    still rises would take a spike of its last points for the peak)."""
    q_smooth = running_mean(q, smooth_points)
    search = np.ones(len(q), bool) if peak_window is None else (
        eps_q <= max(peak_window, eps_q[min(3, len(eps_q) - 1)]))
    half = max(int(smooth_points), 1) // 2
    if len(q) > 2 * half + 1:
        search[len(q) - half:] = False
    ipk = int(np.argmax(np.where(search, q_smooth, -np.inf)))
    return ipk, float(q_smooth[ipk])


def _top_y(sim) -> float:
    return float(sim.segments.a[sim.segments.body == sim.line_index("top")][0, 1])


def wall_speed(settings: BiaxialSettings, pressure: float) -> float:
    """The top wall's compression speed v_max (m/s) at ``pressure`` (N/m), for ``settings``
    already scaled to that pressure."""
    v_max = settings.v_max if settings.v_max is not None else (
        settings.inertial_target * math.sqrt(pressure / settings.density) * 10.0
        * math.sin(math.radians(60)))
    return min(v_max, settings.max_step_travel / settings.dt)


def build(sample: Sample, pressure: float, mu_s: float, mu_r: float, sigma_a: float,
          settings: BiaxialSettings):
    """The Simulation of a biaxial test on ``sample``: membranes, walls, bonds, confinement.
    Returns (sim, membrane, n_bonds)."""
    from slidesim.simulation import Simulation, SolverSettings

    x0, x1, y0, y1 = sample.box
    r = sample.r
    tolerance = settings.tolerance
    if settings.measure == "max_velocity_change":
        tolerance *= wall_speed(settings, pressure)
    sim = Simulation(dt=settings.dt, gravity=None,
                     solver=SolverSettings(tolerance=tolerance, measure=settings.measure,
                                           max_sweeps=settings.max_sweeps,
                                           symmetric=settings.symmetric,
                                           relaxation=settings.relaxation))
    sim.add_domain("grains", mu_s=mu_s, mu_r=mu_r, sigma_a=sigma_a)
    width = x1 - x0
    pad = 0.5 * width
    sim.add_line("bottom", [(x0 - pad, y0), (x1 + pad, y0)])
    sim.add_line("top", [(x1 + pad, y1), (x0 - pad, y1)])
    for wall in ("bottom", "top"):  # frictionless, no adhesion
        sim.set_interaction("grains", wall, mu_s=0.0, mu_r=0.0, sigma_a=0.0)
    sim.add_disks("grains", x=sample.x, r=r, density=settings.density)
    tol = 0.05 * float(r.min())
    left = np.flatnonzero(sample.x[:, 0] - r < x0 + tol)
    right = np.flatnonzero(sample.x[:, 0] + r > x1 - tol)
    n_bonds = sim.create_bonds() if sigma_a > 0 else 0
    # the confining pressure rises linearly over the first half of the confinement phase
    # (a sudden jump from the relaxation pressure throws the membrane disks inwards)
    ramp = 0.5 * settings.confine_time

    def confining(t):
        return pressure * min(t / ramp, 1.0) if ramp > 0 else pressure

    if settings.membrane == "envelope":
        membrane = EnvelopePressure(confining, y0, _top_y, settings.ray_spacing * float(r.min()),
                                    0.1 * float(r.min()), settings.probe_radius * float(r.max()))
    else:
        membrane = MembranePressure(left, right, confining, y0, _top_y)
    sim.add_load(membrane)
    mass = float(np.sum(sim.disks.mass)) / 20.0
    sim.drive_line("top", velocity=(0.0, 0.0), force=lambda t: (0.0, -confining(t) * width),
                   mass=mass, free_axes=(False, True))
    return sim, membrane, n_bonds


def run_biaxial(sample: Sample, pressure: float, mu_s: float, mu_r: float, sigma_a: float,
                settings: BiaxialSettings | None = None, progress=None) -> BiaxialResult:
    """One biaxial test at confining pressure ``pressure`` (N/m)."""
    from dataclasses import replace

    s = settings or BiaxialSettings()
    # rigid disks: the only time scale is ⟨d⟩√(ρ/p), so the step and the phase durations scale
    # as 1/√p from the reference pressure (the same protocol in dimensionless time at every p;
    # membrane disks accelerate ∝ p)
    if s.dt_reference_pressure is not None:
        k = math.sqrt(s.dt_reference_pressure / pressure)
        s = replace(s, dt=s.dt * k, confine_time=s.confine_time * k, ramp_time=s.ramp_time * k)
    start = time.perf_counter()
    sim, membrane, n_bonds = build(sample, pressure, mu_s, mu_r, sigma_a, s)
    y0 = sample.box[2]
    d_mean = float(np.mean(2 * sample.r))

    def width(sim):
        if isinstance(membrane, EnvelopePressure):
            return membrane.width(sim)
        # over the disks that still form the membranes (all of them unless one has left)
        left, right = membrane.members()
        xs = sim.disks.x[:, 0]
        return float(np.mean(xs[right] + sim.disks.r[right]) - np.mean(xs[left] - sim.disks.r[left]))

    # 1. confinement: pressure-controlled top wall and membranes
    sim.run(duration=s.confine_time)
    H0, L0 = _top_y(sim) - y0, width(sim)
    # 2. compression: the top wall's speed ramps from 0 to v_max in ramp_time
    v_max = wall_speed(s, pressure)
    t1 = sim.t
    sim.drive_line("top", velocity=lambda t: (0.0, -v_max * min((t - t1) / s.ramp_time, 1.0)))
    rows = [(0.0, H0, L0, pressure * L0)]
    block = []

    def record(sim):
        # the wall force of a rigid-contact step fluctuates: average it over the block of
        # ``sample_every`` steps between recorded points
        block.append(float(sim.line_resultant("top").force[1]))
        if len(block) == s.sample_every:
            rows.append((sim.t - t1, _top_y(sim) - y0, width(sim), float(np.mean(block))))
            block.clear()

    def done(sim):
        return (H0 - rows[-1][1]) / H0 >= s.strain_max

    sim.run(until=done, callback=record, every=1)
    t, H, L, fv = (np.array(c) for c in zip(*rows))
    eps_1 = -(H - H0) / H0
    eps_2 = -(L - L0) / L0
    sigma_1 = fv / L
    q = sigma_1 - pressure
    eps_q, eps_p = eps_1 - eps_2, eps_1 + eps_2
    ipk, q_peak = find_peak(q, eps_q, s.smooth_points, s.peak_window)
    tail = eps_q >= eps_q[-1] - 0.2 * (eps_q[-1] - eps_q[0])
    q_res = float(np.mean(q[tail]))
    # ψ from the slope of ε_p(ε_q) around the peak
    e_pk = float(eps_q[ipk])
    win = (eps_q >= 0.5 * e_pk) & (eps_q <= 1.5 * e_pk + 0.01)
    if win.sum() >= 3:
        slope = float(np.polyfit(eps_q[win], eps_p[win], 1)[0])
        psi = math.degrees(math.asin(float(np.clip(-slope, -1, 1))))
    else:
        psi = float("nan")
    hist = sim.history_arrays()
    gamma_dot = v_max / (10.0 * d_mean * math.sin(math.radians(60)))
    inertial = gamma_dot * d_mean / math.sqrt(pressure / s.density)
    if inertial > I_WARN:
        warnings.warn(f"biaxial p = {pressure:g} N/m: inertial number I = {inertial:.2g} > "
                      f"{I_WARN:g}, not quasi-static; lower v_max", RuntimeWarning, stacklevel=2)
    return BiaxialResult(
        pressure=float(pressure), t=t, eps_1=eps_1, eps_2=eps_2, eps_q=eps_q, eps_p=eps_p,
        sigma_1=sigma_1, q=q, q_peak=q_peak, q_residual=q_res, sigma1_peak=q_peak + pressure,
        sigma1_residual=q_res + pressure, eps_q_peak=e_pk, dilatancy_deg=psi,
        inertial_number=float(inertial), v_max=float(v_max), n_bonds=int(n_bonds),
        n_bonds_end=int(sim.bonds.n), n_disks=int(sim.disks.n), n_steps=int(sim.n_steps),
        nonconverged_steps=int(sim.nonconverged_steps),
        wall_time_s=time.perf_counter() - start, dt=float(s.dt),
        membrane=s.membrane, membrane_disks=int(sum(len(m) for m in membrane.members(sim))),
        membrane_dropped_max=int(getattr(membrane, "dropped_max", 0)),
        membrane_dropped_end=int(getattr(membrane, "dropped_now", 0)),
        membrane_dropped_steps=int(getattr(membrane, "dropped_steps", 0)),
        sweeps_mean=float(np.mean(hist["sweeps"])),
        sweeps_at_cap=int(np.sum(hist["sweeps"] >= s.max_sweeps)),
        residual_median=float(np.median(hist["residual"])), positions=sim.disks.x.copy(),
        radii=sim.disks.r.copy())


@dataclass
class BiaxialSeries:
    """A series over pressures with its peak and residual envelopes."""

    tests: list[BiaxialResult]
    peak: Envelope
    residual: Envelope
    sample: Sample

    def summary(self) -> dict:
        tests = self.tests
        return {
            "phi_peak_deg": self.peak.phi_deg,
            "phi_res_deg": self.residual.phi_deg,
            "cohesion_peak_pa": self.peak.cohesion,
            "cohesion_res_pa": self.residual.cohesion,
            "adhesion_pa": self.peak.adhesion,
            "dilatancy_deg": float(np.nanmean([r.dilatancy_deg for r in tests])),
            "inertial_number_max": float(max(r.inertial_number for r in tests)),
            "peak_envelope": self.peak.as_dict(),
            "residual_envelope": self.residual.as_dict(),
            "tests": [{"pressure_pa": r.pressure, "q_peak_pa": r.q_peak,
                       "q_residual_pa": r.q_residual, "eps_q_peak": r.eps_q_peak,
                       "dilatancy_deg": r.dilatancy_deg, "inertial_number": r.inertial_number,
                       "v_max_mps": r.v_max, "n_bonds": r.n_bonds, "n_bonds_end": r.n_bonds_end,
                       "n_steps": r.n_steps, "nonconverged_steps": r.nonconverged_steps,
                       "dt_s": r.dt, "retries": r.retries, "membrane": r.membrane,
                       "membrane_disks": r.membrane_disks,
                       "membrane_dropped_max": r.membrane_dropped_max,
                       "membrane_dropped_end": r.membrane_dropped_end,
                       "membrane_dropped_steps": r.membrane_dropped_steps,
                       "sweeps_mean": r.sweeps_mean, "sweeps_at_cap": r.sweeps_at_cap,
                       "residual_median": r.residual_median,
                       "wall_time_s": r.wall_time_s} for r in tests],
            # run_series' Δt/2 retries (a diverged test is rerun once at half the step): the
            # retried tests ran a finer protocol than the others, so they are listed
            "retries": int(sum(r.retries for r in tests)),
            "retried_pressures_pa": [r.pressure for r in tests if r.retries],
            "membrane_dropped_max": int(max(r.membrane_dropped_max for r in tests)),
            "n_disks": tests[0].n_disks,
            "sample_solid_fraction": self.sample.solid_fraction,
            "sample_coordination": self.sample.coordination,
            "sample_relaxation": (asdict(self.sample.report) if self.sample.report is not None
                                  else None),
        }


def run_series(sample: Sample, pressures, mu_s: float, mu_r: float, sigma_a: float,
               settings: BiaxialSettings | None = None, progress=None) -> BiaxialSeries:
    """Biaxial tests on the same sample at each pressure, then both envelopes. A test that
    diverges (``SolverDivergedError``) is rerun once at Δt/2, with a warning; the retry is
    recorded in the result (``retries`` = 1, ``dt``) and in the summary (``retries``,
    ``retried_pressures_pa``). A second divergence is raised."""
    tests = []
    from dataclasses import replace

    from slidesim.errors import SolverDivergedError

    settings = settings or BiaxialSettings()
    for p in pressures:
        try:
            tests.append(run_biaxial(sample, p, mu_s, mu_r, sigma_a, settings))
        except SolverDivergedError as exc:  # one retry with half the time step
            log.warning("biaxial p = %g N/m diverged (%s); retrying with dt/2", p, exc)
            retry = run_biaxial(sample, p, mu_s, mu_r, sigma_a,
                                replace(settings, dt=0.5 * settings.dt))
            retry.retries = 1
            tests.append(retry)
        if progress is not None:
            progress(tests[-1])
    p = np.array([r.pressure for r in tests])
    peak = fit_envelope([r.sigma1_peak for r in tests], p)
    residual = fit_envelope([r.sigma1_residual for r in tests], p)
    return BiaxialSeries(tests, peak, residual, sample)


# ------------------------------------------------------------------------------------ outputs
def write_outputs(series: BiaxialSeries, out, extra: dict | None = None) -> dict:
    """``out``/summary.json, biaxial.h5 (curves, every dataset with a ``units`` attribute) and
    figures/ (stress–strain and volumetric curves, Mohr circles with both envelopes)."""
    import json
    from pathlib import Path

    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    summary = series.summary()
    summary.update(extra or {})
    with h5py.File(out / "biaxial.h5", "w") as f:
        f.attrs["description"] = "slidesim biaxial series: curves per confining pressure"
        for k, r in enumerate(series.tests):
            g = f.create_group(f"test_{k}")
            g.attrs["pressure_pa"] = r.pressure
            for name, data, units, info in (
                    ("t", r.t, "s", "time since the start of the compression"),
                    ("eps_1", r.eps_1, "1", "major strain −(H − H0)/H0"),
                    ("eps_2", r.eps_2, "1", "minor strain −(L − L0)/L0"),
                    ("eps_q", r.eps_q, "1", "deviatoric strain ε1 − ε2"),
                    ("eps_p", r.eps_p, "1", "volumetric strain ε1 + ε2 (< 0: dilatant)"),
                    ("sigma_1", r.sigma_1, "N/m", "σ1 = F_v/⟨L⟩"),
                    ("q", r.q, "N/m", "deviator σ1 − σ2")):
                ds = g.create_dataset(name, data=data)
                ds.attrs["units"] = units
                ds.attrs["description"] = info
    json_summary = finite(json.loads(json.dumps(summary, default=float)))
    write_text(out / "summary.json", json.dumps(json_summary, indent=2, allow_nan=False))

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for r in series.tests:
        ax1.plot(r.eps_q, r.q / 1e6, label=f"p = {r.pressure / 1e6:g} MN/m")
        ax2.plot(r.eps_q, r.eps_p)
    ax1.set(xlabel="ε_q", ylabel="q = σ1 − σ2 (MN/m)", title="stress–strain")
    ax1.legend(fontsize=8)
    ax2.set(xlabel="ε_q", ylabel="ε_p (< 0 dilatant)", title="volumetric strain")
    fig.tight_layout()
    fig.savefig(out / "figures" / "stress_strain.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, env, which in ((axes[0], series.peak, "peak"), (axes[1], series.residual, "residual")):
        smax = 0.0
        for r in series.tests:
            s1 = r.sigma1_peak if which == "peak" else r.sigma1_residual
            c, rad = 0.5 * (s1 + r.pressure), 0.5 * (s1 - r.pressure)
            th = np.linspace(0, np.pi, 100)
            ax.plot((c + rad * np.cos(th)) / 1e6, rad * np.sin(th) / 1e6, color="0.4")
            smax = max(smax, s1)
        sig = np.linspace(0, smax, 10)
        ax.plot(sig / 1e6, envelope_line(env, sig) / 1e6, "r-",
                label=f"φ* = {env.phi_deg:.1f} ± {env.phi_ci95_deg:.1f}°, "
                      f"c = {env.cohesion / 1e3:.0f} ± {env.cohesion_ci95 / 1e3:.0f} kN/m")
        ax.set(xlabel="σ (MN/m)", ylabel="τ (MN/m)", title=f"Mohr circles, {which}", aspect="equal")
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out / "figures" / "mohr_circles.png", dpi=120)
    plt.close(fig)
    return json_summary


# ------------------------------------------------------------------------- several samples
@dataclass
class SeedAverage:
    """The mean over several samples (seeds) of a series' results, with the standard error of
    the mean (std/√k) and the 95 % half-width (Student's t, k − 1 dof) of each."""

    values: dict
    mean: dict
    stderr: dict
    ci95: dict
    n_seeds: int


def average_over_seeds(summaries: list[dict], keys=("phi_peak_deg", "cohesion_peak_pa",
                                                      "adhesion_pa", "phi_res_deg",
                                                      "dilatancy_deg")) -> SeedAverage:
    """Average ``BiaxialSeries.summary()`` dicts of several seeds (docs/labtests.md)."""
    from scipy import stats

    k = len(summaries)
    values = {key: [float(s[key]) if s.get(key) is not None else float("nan")
                    for s in summaries] for key in keys}
    mean = {key: float(np.nanmean(v)) for key, v in values.items()}
    std = {key: float(np.nanstd(v, ddof=1)) if k > 1 else float("nan") for key, v in values.items()}
    stderr = {key: std[key] / math.sqrt(k) for key in keys}
    tq = float(stats.t.ppf(0.975, k - 1)) if k > 1 else float("nan")
    return SeedAverage(values, mean, stderr, {key: tq * stderr[key] for key in keys}, k)
