import math

import numpy as np
import pytest

from slidesim.case import load_case
from slidesim.errors import InputError
from slidesim.loads.water_table import (GAMMA_W, HeightSchedule, PlaneTable, PolylineTable,
                                        WaterTable, line_forces)
from slidesim.simulation import Simulation


def _sim(points, radii):
    sim = Simulation(dt=1e-3)
    sim.add_domain("d")
    sim.add_line("SR", [(0.0, 100.0 * math.tan(math.radians(20))), (100.0, 0.0)])
    sim.add_disks("d", x=points, r=radii)
    sim.mark_reference()
    return sim


def test_buoyancy_value_and_direction_parallel_to_bedding():
    theta = math.radians(20)
    sr = np.array([(0.0, 100.0 * math.tan(theta)), (100.0, 0.0)])
    table = PlaneTable.parallel_to(sr)
    assert table.dip_deg == pytest.approx(20.0)
    n = np.array([math.sin(theta), math.cos(theta)])
    below = sr[1] + np.array([-50 * math.cos(theta), 50 * math.sin(theta)]) + 1.0 * n
    above = below + 5.0 * n
    sim = _sim([below, above], [0.5, 0.7])
    water = WaterTable(table, HeightSchedule.constant_rate(1.0, 3.0))
    f = water.forces(sim, t=10.0)
    assert water.submerged(sim, t=10.0).tolist() == [True, False]
    assert np.linalg.norm(f[0]) == pytest.approx(math.pi * 0.25 * GAMMA_W * math.cos(theta))
    assert f[0] / np.linalg.norm(f[0]) == pytest.approx(n)
    assert f[1] == pytest.approx([0.0, 0.0])


def test_apply_adds_force_and_switches_off_after_dc():
    sim = _sim([(10.0, 20.0), (20.0, 20.0)], 0.5)
    water = WaterTable(PlaneTable((0.0, 0.0), 0.0), HeightSchedule.table([(0, 100.0)]), d_c=5.0)
    sim.add_load(water)  # so that remove_disks remaps its latch
    force, torque = np.zeros((2, 2)), np.zeros(2)
    water.apply(sim, 0.0, force, torque)
    assert force[:, 1] == pytest.approx(math.pi * 0.25 * GAMMA_W)
    sim.disks.x[1] += (4.0, 3.5)  # 5.32 m > D_c
    force[:] = 0
    water.apply(sim, 0.1, force, torque)
    assert force[0, 1] > 0 and force[1, 1] == 0.0
    assert water.active(sim).tolist() == [True, False]
    sim.disks.x[1] -= (4.0, 3.5)  # back: stays off (irreversible)
    force[:] = 0
    water.apply(sim, 0.2, force, torque)
    assert force[1, 1] == 0.0
    # removal of disk 0 remaps the latch
    sim.remove_disks([True, False])
    assert water.switched_off.tolist() == [True]


def test_schedules():
    rate = HeightSchedule.constant_rate(0.5, 40.0)
    assert rate(-1) == 0 and rate(10) == pytest.approx(5.0) and rate(200) == 40.0
    table = HeightSchedule.table([(0, 0), (10, 5), (20, 5), (30, 10)])
    assert table(5) == pytest.approx(2.5) and table(15) == 5 and table(25) == pytest.approx(7.5)
    assert table(99) == 10
    steps = HeightSchedule.stepwise(2.0, 5.0, hold_s=10.0, rise_rate_m_s=1.0)
    assert [steps(t) for t in (1, 2, 5, 12.5, 14, 26, 40)] == pytest.approx([1, 2, 2, 2.5, 4, 5, 5])
    with pytest.raises(InputError):
        HeightSchedule.table([(0, 1), (0, 2)])
    water = WaterTable(PlaneTable((0, 0), 0), rate, start_time=100.0)
    assert water.level(110.0) == pytest.approx(5.0) and water.level(50.0) == 0.0


def test_stepwise_hold_until_at_rest():
    class Stats:
        max_velocity = 1.0

    class FakeSim:
        stats = Stats()

    s = HeightSchedule.stepwise(1.0, 3.0, hold_s=1.0, at_rest_velocity_m_s=0.1)
    sim = FakeSim()
    for tau in np.arange(0, 5, 0.5):
        s.update(sim, tau)
    assert s(5.0) == 1.0  # still moving: holds at the first step
    sim.stats.max_velocity = 0.0
    s.update(sim, 5.0)
    assert s(4.9) == 1.0 and s(5.0) == 2.0  # next step starts at τ = 5 (instant rise)


def test_pore_pressure_resultant_exact():
    theta = math.radians(20)
    water = WaterTable(PlaneTable((100.0, 0.0), 20.0), HeightSchedule.table([(0, 4.0)]))
    sr = [(0.0, 100 * math.tan(theta)), (100.0, 0.0)]
    length = 100 / math.cos(theta)
    assert water.pore_pressure_resultant(sr, 0.0) == pytest.approx(GAMMA_W * math.cos(theta) * 4.0 * length)
    # horizontal table over a vertical wall: ∫ γ_w z dz = γ_w h² / 2
    flat = WaterTable(PlaneTable((0.0, 0.0), 0.0), HeightSchedule.table([(0, 3.0)]))
    assert flat.pore_pressure_resultant([(0, 10), (0, 0)], 0.0) == pytest.approx(GAMMA_W * 4.5)
    poly = WaterTable(PolylineTable(((0, 0), (10, 0), (20, 10))), HeightSchedule.table([(0, 2.0)]))
    assert poly.pore_pressure_resultant([(0, 0), (10, 0)], 0.0) == pytest.approx(GAMMA_W * 2 * 10)
    # on the 45° part p = γ_w cos² α · 2 m along √200 m
    assert poly.pore_pressure_resultant([(10, 0), (20, 10)], 0.0) == pytest.approx(GAMMA_W * 0.5 * 2 * math.sqrt(200))


def test_pore_pressure_on_a_polyline_crossing_a_plane_table_sums_its_submerged_pieces():
    """A stepped line under a horizontal table at 3 m, p = γ_w (3 − y) below it: a riser from
    5 m to 0 (γ_w 3²/2), a riser 0–1 m (mean 2.5 γ_w over 1 m), a tread at 1 m (2 γ_w over
    4 m), a riser 1–4 m crossing the table (γ_w 2²/2), a tread at 4 m above the table (0), a
    riser 4–2 m crossing it downwards (γ_w 1²/2): every case of the per-segment positive part,
    summed at once."""
    flat = WaterTable(PlaneTable((0.0, 0.0), 0.0), HeightSchedule.table([(0, 3.0)]))
    line = [(0, 5), (0, 0), (0, 1), (4, 1), (4, 4), (8, 4), (8, 2)]
    expected = GAMMA_W * (4.5 + 2.5 + 8.0 + 2.0 + 0.0 + 0.5)
    assert flat.pore_pressure_resultant(line, 0.0) == pytest.approx(expected, rel=1e-12)


def test_polyline_table_force_is_normal_to_the_local_segment():
    table = PolylineTable(((0, 0), (10, 0), (20, 10)))
    f = table.force_per_volume(np.array([(5.0, -1.0), (15.0, 4.0)]), GAMMA_W)
    assert f[0] == pytest.approx([0.0, GAMMA_W])
    c = math.cos(math.radians(45))
    assert f[1] == pytest.approx(GAMMA_W * c * np.array([-c, c]))


def test_line_forces_and_from_case():
    loaded = load_case("cases/jiufengershan/quick.yaml")
    water = WaterTable.from_case(loaded.case, loaded.section)
    assert water.geometry.dip_deg == pytest.approx(21.0, abs=1e-3)
    assert water.level(20.0) == pytest.approx(10.0) and water.level(1e3) == 40.0
    sim = Simulation(dt=1e-3)
    sim.add_domain("d")
    sim.add_line("SR", loaded.section.line("SR").points)
    sim.add_disks("d", x=[(700.0, 537.4 - 0.38386 * 700 + 3.0)], r=1.0)
    sim.mark_reference()
    sim.t = 20.0
    out = line_forces(sim, water, "SR")
    theta = math.radians(water.geometry.dip_deg)
    assert out["pore_pressure"] == pytest.approx(GAMMA_W * math.cos(theta) * 10.0 * 1499.5995, rel=1e-6)
    assert out["buoyancy_normal"] == pytest.approx(math.pi * GAMMA_W * math.cos(theta))
    assert set(out) >= {"normal_effective", "pore_pressure", "tangential"}


def test_slab_effective_normal_drops_by_the_buoyancy():
    """Two rows of disks at rest on a 20° bed: ΔN' equals the normal part of Σ F_p."""
    from slidesim.simulation import SolverSettings

    th = math.radians(20)
    down, up = np.array([math.cos(th), -math.sin(th)]), np.array([math.sin(th), math.cos(th)])
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-8, max_sweeps=2000))
    sim.add_domain("d", mu_s=0.9, mu_r=0.5)
    sim.add_line("bed", [-30 * down, 30 * down])
    sim.set_interaction("d", "bed", mu_s=0.9, mu_r=1e3)
    x = [k * down + 0.5 * up for k in range(-5, 5)]
    x += [(k + 0.5) * down + (0.5 + math.sqrt(3) / 2) * up for k in range(-5, 4)]
    sim.add_disks("d", x=x, r=0.5)
    sim.run(duration=0.2)
    sim.mark_reference()
    dry = sim.line_resultant("bed").normal
    bed = np.vstack([sim.segments.a[0], sim.segments.b[0]])
    water = WaterTable(PlaneTable.parallel_to(bed), HeightSchedule.constant_rate(10, 3.0),
                       start_time=sim.t)
    sim.add_load(water)
    sim.run(duration=0.4)
    out = line_forces(sim, water, "bed")
    assert water.active(sim).all()
    assert dry - out["normal_effective"] == pytest.approx(out["buoyancy_normal"], rel=1e-6)
