"""The engine's cases of the analytic verification suite (:mod:`slidesim.verification`).

Each case builds a small scene with the public :class:`~slidesim.simulation.Simulation` API,
measures one quantity and compares it with its exactly known value. A case returns one or more
:class:`CaseResult` rows: expected, measured, error (in the unit the tolerance is given in) and
tolerance. Tolerances are those of the engine issue: thresholds on an incline within 0.5°,
static forces within 1e-3 relative, rolling acceleration within 1 %, a bonded chain that holds
at 0.95 f_a and breaks at 1.05 f_a, restitution 1 conserving kinetic energy within 1 %,
restitution 0 leaving no rebound, and a relaxed 1000-disk pile drifting less than 1e-3 ⟨d⟩
over 2 s.

Incline cases tilt a line by θ rather than gravity; the disk starts tangent to the line.
For a disk on a line the rolling law uses ℓ = r (the lever arm of eq. 2.62), so a disk with
sliding blocked starts rolling at tan θ = μ_r ℓ / r = μ_r.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from slidesim.loads.base import GRAVITY_M_S2 as G
from slidesim.simulation import Simulation, SolverSettings

RADIUS = 0.5
DENSITY = 2600.0


@dataclass
class CaseResult:
    name: str
    expected: float
    measured: float
    error: float
    tolerance: float
    passed: bool
    unit: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def _result(name, expected, measured, tolerance, unit="", relative=False) -> CaseResult:
    error = abs(measured - expected)
    if relative:
        error = error / abs(expected) if expected != 0 else error
    return CaseResult(name, float(expected), float(measured), float(error), float(tolerance),
                      bool(error <= tolerance), unit)


# ------------------------------------------------------------------------- incline scenes
def incline_scene(angle_deg: float, mu_s: float, mu_r: float, dt: float = 1e-3,
                  tolerance: float = 1e-8, line: str = "incline"):
    """A disk of radius 0.5 m resting on a 200 m line inclined by angle_deg (downslope +x).

    Returns (sim, down, up): the simulation and the unit vectors down the slope and normal to it.
    """
    a = math.radians(angle_deg)
    down = np.array([math.cos(a), -math.sin(a)])
    up_normal = np.array([math.sin(a), math.cos(a)])
    sim = Simulation(dt=dt, solver=SolverSettings(tolerance=tolerance, max_sweeps=200))
    sim.add_domain("disk", mu_s=mu_s, mu_r=mu_r)
    sim.add_line(line, [-100 * down, 100 * down])
    sim.set_interaction("disk", line, mu_s=mu_s, mu_r=mu_r)
    sim.add_disks("disk", x=[RADIUS * up_normal], r=RADIUS, density=DENSITY)
    return sim, down, up_normal


def _incline(angle_deg: float, mu_s: float, mu_r: float) -> Simulation:
    return incline_scene(angle_deg, mu_s, mu_r)[0]


def _moves(angle_deg, mu_s, mu_r, what: str, duration: float = 0.4) -> bool:
    """Whether the disk slides ('slide': contact point slips) or moves at all ('move')."""
    sim = _incline(angle_deg, mu_s, mu_r)
    sim.run(duration=duration)
    if what == "slip":
        a = math.radians(angle_deg)
        down = np.array([math.cos(a), -math.sin(a)])
        slip = float(sim.disks.v[0] @ down + sim.disks.omega[0] * RADIUS)
        return abs(slip) > 1e-6
    return float(np.linalg.norm(sim.disks.x[0] - sim.disks.x_ref[0])) > 1e-8


def _threshold(mu_s, mu_r, what, low, high, iterations=9) -> float:
    """Bisection on the incline angle (degrees) between 'at rest' and 'moving'."""
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        if _moves(mid, mu_s, mu_r, what):
            high = mid
        else:
            low = mid
    return 0.5 * (low + high)


def case_sliding_threshold() -> list[CaseResult]:
    """Rolling blocked (μ_r large): a disk behaves as a block and slides at tan θ = μ_s."""
    mu_s = 0.4
    expected = math.degrees(math.atan(mu_s))
    measured = _threshold(mu_s, 1e3, "move", expected - 5, expected + 5)
    return [_result("incline: sliding threshold, rolling blocked (tan θ = μ_s)", expected,
                    measured, 0.5, "deg")]


def case_sliding_acceleration() -> list[CaseResult]:
    """Above the threshold the blocked disk accelerates at g(sin θ − μ_s cos θ)."""
    mu_s, angle = 0.4, 30.0
    sim = _incline(angle, mu_s, 1e3)
    sim.run(duration=1.0)
    a = math.radians(angle)
    expected = G * (math.sin(a) - mu_s * math.cos(a))
    measured = float(np.linalg.norm(sim.disks.v[0])) / sim.t
    return [_result("incline: sliding acceleration g(sin θ − μ_s cos θ)", expected, measured,
                    0.01, "relative", relative=True)]


def case_sliding_dissipation() -> list[CaseResult]:
    """Energy ledger (slidesim.step.energy): the blocked disk sliding down 30° with μ_s = 0.4
    dissipates μ_s m g cos θ per metre slid, and gravity's work equals the KE gained plus it."""
    mu_s, angle = 0.4, 30.0
    sim, down, _ = incline_scene(angle, mu_s, 1e3)
    x0 = sim.disks.x[0].copy()
    dissipated = 0.0
    for _ in range(1000):
        dissipated -= sim.step().contact_work
    a = math.radians(angle)
    slid = float((sim.disks.x[0] - x0) @ down)
    expected = mu_s * float(sim.disks.mass[0]) * G * math.cos(a) * slid
    return [_result("energy: friction dissipation μ_s m g cos θ × distance slid", expected,
                    dissipated, 0.01, "relative", relative=True)]


def case_rolling_threshold() -> list[CaseResult]:
    """Sliding blocked (μ_s large): rolling starts at tan θ = μ_r (ℓ = r on a line)."""
    mu_r = 0.1
    expected = math.degrees(math.atan(mu_r))
    measured = _threshold(2.0, mu_r, "move", expected - 4, expected + 4)
    return [_result("incline: rolling threshold (tan θ = μ_r ℓ / r, ℓ = r)", expected, measured,
                    0.5, "deg")]


def case_free_rolling() -> list[CaseResult]:
    """No rolling friction, no slip: a = ⅔ g sin θ."""
    angle = 10.0
    sim = _incline(angle, 0.5, 0.0)
    sim.run(duration=1.0)
    expected = 2.0 / 3.0 * G * math.sin(math.radians(angle))
    measured = float(np.linalg.norm(sim.disks.v[0])) / sim.t
    return [_result("incline: free rolling acceleration ⅔ g sin θ", expected, measured, 0.01,
                    "relative", relative=True)]


def case_slip_threshold() -> list[CaseResult]:
    """A rolling disk (μ_r = 0) starts to slip once tan θ > 3 μ_s."""
    mu_s = 0.1
    expected = math.degrees(math.atan(3 * mu_s))
    measured = _threshold(mu_s, 0.0, "slip", expected - 5, expected + 5)
    return [_result("incline: rolling disk slips at tan θ = 3 μ_s", expected, measured, 0.5,
                    "deg")]


# ------------------------------------------------------------------------- static forces
def case_static_column(n: int = 20) -> list[CaseResult]:
    """A column of equal disks on a floor: the base force equals the column's weight."""
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-8, max_sweeps=20000))
    sim.add_domain("column", mu_s=0.5)
    sim.add_line("floor", [(-5, 0), (5, 0)])
    sim.add_disks("column", x=np.column_stack([np.zeros(n), RADIUS + 2 * RADIUS * np.arange(n)]),
                  r=RADIUS, density=DENSITY)
    sim.run(duration=0.2)
    weight = float(sim.disks.mass.sum()) * G
    measured = sim.line_resultant("floor").normal
    return [_result(f"static column of {n} disks: base force = weight", weight, measured, 1e-3,
                    "relative", relative=True)]


# ------------------------------------------------------------------------- cemented bonds
def _hanging_chain(load_ratio: float, n: int = 5) -> tuple[Simulation, float]:
    """n bonded disks hanging from a ceiling line; gravity set so the top bond carries
    load_ratio × f_a. Returns the simulation and f_a."""
    sigma_a = 1e4  # N/m
    f_a = sigma_a * 2 * RADIUS  # disk–line bond: ℓ = 2 r
    mass = DENSITY * math.pi * RADIUS**2
    g = load_ratio * f_a / (n * mass)
    sim = Simulation(dt=1e-3, gravity=(0.0, -g),
                     solver=SolverSettings(tolerance=1e-8, max_sweeps=5000))
    sim.add_domain("chain", mu_s=0.5, sigma_a=sigma_a)
    sim.add_line("ceiling", [(-5, 0), (5, 0)])
    sim.set_interaction("chain", "ceiling", mu_s=0.5, sigma_a=sigma_a)
    sim.add_disks("chain", x=np.column_stack([np.zeros(n), -RADIUS - 2 * RADIUS * np.arange(n)]),
                  r=RADIUS, density=DENSITY)
    created = sim.create_bonds()
    assert created == n, f"expected {n} bonds, created {created}"
    return sim, f_a


def case_bonded_chain() -> list[CaseResult]:
    """A hanging bonded chain holds at 0.95 f_a and breaks (and falls) at 1.05 f_a."""
    rows = []
    for ratio, should_hold in ((0.95, True), (1.05, False)):
        sim, f_a = _hanging_chain(ratio)
        sim.run(duration=1.0)
        intact = sim.bonds.n
        fell = float(sim.disks.x[:, 1].max()) < -RADIUS - 0.05
        holds = intact == 5 and not fell
        rows.append(CaseResult(f"bonded chain at {ratio:.2f} f_a {'holds' if should_hold else 'breaks'}",
                               1.0 if should_hold else 0.0, 1.0 if holds else 0.0,
                               0.0 if holds == should_hold else 1.0, 0.0, holds == should_hold,
                               "1 = holds"))
    # the tension the top bond carries while it holds equals the chain's weight
    sim, f_a = _hanging_chain(0.95)
    sim.run(duration=0.2)
    rows.append(_result("bonded chain: top bond tension = weight (0.95 f_a)", 0.95 * f_a,
                        -float(sim.line_resultant("ceiling").force[1]), 1e-3, "relative", relative=True))
    return rows


# ------------------------------------------------------------------------- collisions
def _collision(restitution: float, speed: float = 2.0) -> Simulation:
    sim = Simulation(dt=1e-4, gravity=None, solver=SolverSettings(tolerance=1e-10, max_sweeps=200))
    sim.add_domain("balls", mu_s=0.3, restitution_n=restitution, restitution_t=0.0)
    sim.add_disks("balls", x=[(-1.0, 0.0), (1.0, 0.0)], r=[RADIUS, RADIUS * 0.8], density=DENSITY,
                  v=[(speed, 0.0), (-speed, 0.0)])
    sim.run(duration=1.0)
    return sim


def case_restitution() -> list[CaseResult]:
    """Head-on collisions: ρ_n = 1 conserves kinetic energy, ρ_n = 0 leaves no rebound;
    momentum is conserved in both."""
    rows = []
    speed = 2.0
    for e in (1.0, 0.0):
        sim = _collision(e, speed)
        m = sim.disks.mass
        p0 = m[0] * speed - m[1] * speed
        ke0 = 0.5 * (m[0] + m[1]) * speed**2
        p1 = float(m @ sim.disks.v[:, 0])
        rows.append(_result(f"collision ρ_n = {e:g}: momentum", p0, p1, 1e-6 * abs(m[0] * speed),
                            "N·s"))
        if e == 1.0:
            rows.append(_result("collision ρ_n = 1: kinetic energy conserved", ke0,
                                sim.kinetic_energy(), 0.01, "relative", relative=True))
        else:
            separation = float(sim.disks.v[0, 0] - sim.disks.v[1, 0])
            rows.append(_result("collision ρ_n = 0: no rebound (relative velocity after)", 0.0,
                                separation, 1e-6 * speed, "m/s"))
    # a disk dropped onto a floor with ρ_n = 0 does not bounce
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-10))
    sim.add_domain("ball")
    sim.add_line("floor", [(-5, 0), (5, 0)])
    sim.add_disks("ball", x=[(0.0, 2.0)], r=RADIUS, density=DENSITY)
    sim.run(duration=1.0)
    rows.append(_result("drop on a floor, ρ_n = 0: no rebound (vertical velocity after)", 0.0,
                        float(sim.disks.v[0, 1]), 1e-6, "m/s"))
    return rows


# ------------------------------------------------------------------------- granular pile
def relaxed_pile(n: int = 1000, seed: int = 0, mu_s: float = 0.5,
                 tolerance: float = 1e-4) -> Simulation:
    """n disks (d 0.8–1.2 m) deposited densely in a box, relaxed under gravity until the
    largest speed is below 0.1 mm/s (at most 20 s)."""
    from slidesim.packing import settled_pile

    sim = settled_pile(n, 0.8, 1.2, seed=seed, mu_s=mu_s, dt=2e-3,
                       solver=SolverSettings(tolerance=tolerance, max_sweeps=5000))
    sim.run(duration=20.0, until=lambda s: s.n_steps > 100 and s.stats.max_velocity < 1e-4)
    return sim


def case_pile_at_rest() -> list[CaseResult]:
    """A relaxed 1000-disk frictional pile stays at rest: drift over 2 s < 1e-3 ⟨d⟩."""
    sim = relaxed_pile(1000)
    sim.mark_reference()
    sim.run(duration=2.0)
    mean_d = float(2 * sim.disks.r.mean())
    drift = float(sim.displacement().max()) / mean_d
    return [_result("relaxed 1000-disk pile: max drift over 2 s / ⟨d⟩", 0.0, drift, 1e-3,
                    "⟨d⟩")]


ENGINE_CASES: dict[str, Callable[[], list[CaseResult]]] = {
    "sliding_threshold": case_sliding_threshold,
    "sliding_acceleration": case_sliding_acceleration,
    "sliding_dissipation": case_sliding_dissipation,
    "rolling_threshold": case_rolling_threshold,
    "free_rolling": case_free_rolling,
    "slip_threshold": case_slip_threshold,
    "static_column": case_static_column,
    "bonded_chain": case_bonded_chain,
    "restitution": case_restitution,
    "pile_at_rest": case_pile_at_rest,
}
"""The engine's cases by name, in the order the suite runs them."""
