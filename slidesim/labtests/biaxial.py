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

The membranes are in :mod:`slidesim.labtests.membrane`, the outputs and the average over seeds
in :mod:`slidesim.labtests.biaxial_outputs`; both are importable from here.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from slidesim.labtests.biaxial_outputs import SeedAverage, average_over_seeds, write_outputs
from slidesim.labtests.membrane import (EnvelopePressure, MembranePressure, _envelope_forces,
                                        _first_hits)
from slidesim.labtests.mohr_coulomb import Envelope, fit_envelope
from slidesim.labtests.sample import Sample

log = logging.getLogger(__name__)

I_WARN = 1e-2

__all__ = ["BiaxialResult", "BiaxialSeries", "BiaxialSettings", "EnvelopePressure",
           "I_WARN", "MembranePressure", "SeedAverage", "average_over_seeds", "build",
           "find_peak", "run_biaxial", "run_series", "running_mean", "wall_speed",
           "write_outputs"]
_PRIVATE = (_envelope_forces, _first_hits)
"""Kernels of :mod:`slidesim.labtests.membrane`, re-exported for code written against one module."""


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
            "sample_relaxation": (self.sample.report.as_dict()
                                  if self.sample.report is not None else None),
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
