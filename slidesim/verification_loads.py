"""The loads' cases of the analytic verification suite (:mod:`slidesim.verification`):
buoyancy of a submerged disk, slip weakening switching at D_c.
"""

from __future__ import annotations

import math

import numpy as np

from slidesim.loads.base import DiskForces
from slidesim.loads.line_strength import LineStrength
from slidesim.loads.water_table import GAMMA_W, HeightSchedule, PlaneTable, WaterTable
from slidesim.simulation import Simulation, SolverSettings
from slidesim.verification_engine import DENSITY, RADIUS, CaseResult, G, _result, incline_scene


def _incline_scene(angle_deg: float, mu_s: float, mu_r: float, dt: float = 1e-3):
    """A disk (r 0.5 m) tangent to a 200 m line "bed" inclined by angle_deg, downslope +x."""
    sim, down, up = incline_scene(angle_deg, mu_s, mu_r, dt=dt, tolerance=1e-10, line="bed")
    sim.mark_reference()
    return sim, down, up


def case_buoyancy() -> list[CaseResult]:
    """A disk on a floor under a table rising 0 → 3 m in 1 s: the floor force is the weight
    while dry and weight − V γ_w once submerged; on a 20° incline with a table parallel to it,
    F_p = V γ_w cos θ is normal to the bedding (5.9): the normal force is (m g − V γ_w) cos θ
    and the tangential force keeps m g sin θ."""
    rows = []
    volume = math.pi * RADIUS**2
    # horizontal floor
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-10, max_sweeps=200))
    sim.add_domain("disk", mu_s=0.5)
    sim.add_line("floor", [(-5, 0), (5, 0)])
    sim.add_disks("disk", x=[(0.0, RADIUS)], r=RADIUS, density=DENSITY)
    water = WaterTable(PlaneTable((0.0, 0.0), 0.0),
                       HeightSchedule.table([(0.0, 0.0), (1.0, 3.0)]), start_time=0.1)
    sim.add_load(water)
    sim.mark_reference()
    weight = float(sim.disks.mass[0]) * G
    sim.run(duration=0.1)  # dry (h = 0, centre 0.5 m above)
    rows.append(_result("buoyancy: floor force while dry = weight", weight,
                        sim.line_resultant("floor").normal, 1e-3, "relative", relative=True))
    sim.run(duration=1.2)
    rows.append(_result("buoyancy: floor force submerged = weight − V γ_w", weight - volume * GAMMA_W,
                        sim.line_resultant("floor").normal, 1e-3, "relative", relative=True))
    # incline, table parallel to the bed
    angle = 20.0
    theta = math.radians(angle)
    sim, down, up = _incline_scene(angle, 0.8, 1e3)
    bed = np.asarray(sim.segments.a[0]), np.asarray(sim.segments.b[0])
    water = WaterTable(PlaneTable.parallel_to(np.vstack(bed)), HeightSchedule.constant_rate(10.0, 3.0))
    sim.add_load(water)
    sim.run(duration=1.0)
    res = sim.line_resultant("bed")
    mass = float(sim.disks.mass[0])
    rows.append(_result("buoyancy on a 20° incline: normal force = (m g − V γ_w) cos θ",
                        (mass * G - volume * GAMMA_W) * math.cos(theta), res.normal, 1e-3,
                        "relative", relative=True))
    rows.append(_result("buoyancy on a 20° incline: tangential force = m g sin θ",
                        mass * G * math.sin(theta), abs(res.tangential), 1e-3, "relative",
                        relative=True))
    f = water.forces(sim)[0]
    rows.append(_result("buoyancy on a 20° incline: F_p angle to the bed normal (deg)", 0.0,
                        math.degrees(math.acos(min(1.0, float(f @ up) / np.linalg.norm(f)))),
                        1e-6, "deg"))
    return rows


def case_slip_weakening() -> list[CaseResult]:
    """A block-like disk (rolling blocked) on a 20° line with μ₀ = 0.5 > tan θ = 0.364 > μ_c =
    0.1, pushed downslope by a constant force (0.2 m g on top of the deficit): it slides with
    μ₀ and switches to μ_c when its displacement exceeds D_c = 5 m; the displacement at the
    switch is within one step's travel of D_c, and the accelerations before and after are
    g(sin θ − μ cos θ) + F/m."""
    angle, mu_0, mu_c, d_c = 20.0, 0.5, 0.1, 5.0
    theta = math.radians(angle)
    sim, down, up = _incline_scene(angle, mu_0, 1e3)
    mass = float(sim.disks.mass[0])
    push = mass * G * (mu_0 * math.cos(theta) - math.sin(theta) + 0.2)
    sim.add_load(DiskForces([0], force=push * down))
    strength = LineStrength("bed", mu_c=mu_c, d_c=d_c).attach(sim)
    samples = []  # (t, displacement, speed) at each step
    while strength.weakened(sim)[0] == False and sim.t < 10.0:
        sim.step()
        samples.append((sim.t, float(sim.displacement()[0]), float(sim.disks.v[0] @ down)))
    switch_d = float(strength.switch_displacement[0])
    travel = samples[-1][2] * sim.dt
    rows = [_result("slip weakening: displacement at the switch vs D_c (tol: one step's travel)", d_c, switch_d,
                    travel, "m")]
    a_before = samples[-2][2] / samples[-2][0]
    rows.append(_result("slip weakening: acceleration before the switch (μ₀)",
                        G * (math.sin(theta) - mu_0 * math.cos(theta)) + push / mass, a_before,
                        0.01, "relative", relative=True))
    v0, t0 = float(sim.disks.v[0] @ down), sim.t
    sim.run(duration=0.5)
    a_after = (float(sim.disks.v[0] @ down) - v0) / (sim.t - t0)
    rows.append(_result("slip weakening: acceleration after the switch (μ_c)",
                        G * (math.sin(theta) - mu_c * math.cos(theta)) + push / mass, a_after,
                        0.01, "relative", relative=True))
    return rows


LOAD_CASES = {"buoyancy": case_buoyancy, "slip_weakening": case_slip_weakening}
"""The loads' cases by name, in the order the suite runs them."""
