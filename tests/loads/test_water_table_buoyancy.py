"""Buoyancy by centre or by submerged area (``triggers.water_table.buoyancy``)."""

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from slidesim.case import CaseError, load_case, parse_case
from slidesim.errors import InputError
from slidesim.loads.water_table import (GAMMA_W, HeightSchedule, PlaneTable, PolylineTable,
                                        WaterTable, submerged_area)
from slidesim.simulation import Simulation
from slidesim.yaml_input import load_yaml

JIU = Path(__file__).resolve().parents[2] / "cases" / "jiufengershan"


def _sim(points, radii):
    sim = Simulation(dt=1e-3)
    sim.add_domain("d")
    sim.add_disks("d", x=points, r=radii)
    sim.mark_reference()
    return sim


def _still(h):
    return HeightSchedule.table([(0.0, h)])


# ------------------------------------------------------------------------ the segment area
@pytest.mark.parametrize("r", [0.5, 1.0, 4.5])
def test_segment_area_at_the_bottom_the_centre_and_the_top(r):
    d = np.array([-2 * r, -r, 0.0, r, 3 * r])
    area = submerged_area(d, np.full(5, r))
    assert area[:2].tolist() == [0.0, 0.0]
    assert area[2] == pytest.approx(math.pi * r * r / 2, rel=1e-15)
    assert area[3:] == pytest.approx(math.pi * r * r, rel=1e-15)


DEPTHS = (-1.999, -1.5, -0.7, -0.1, 0.0, 0.3, 1.0, 1.8, 1.9999)


def test_segment_area_against_the_disk_cut_by_a_half_plane():
    """Independent of the formula: a 4 096-gon disk clipped by shapely; the polygon misses
    less than its whole deficit πr² − area (≈ 5e-6 m² here) of any cut."""
    r = 2.0
    disk = shapely.Point(0.0, 0.0).buffer(r, quad_segs=1024)
    deficit = math.pi * r * r - disk.area
    assert 0 < deficit < 1e-5
    for d in DEPTHS:
        # the table is the line s = d (s upwards from the centre); below it is wet
        wet = shapely.box(-3 * r, -3 * r, 3 * r, d)
        expected = disk.intersection(wet).area
        got = submerged_area(np.array([d]), np.array([r]))[0]
        assert expected <= got <= expected + deficit, d


def test_segment_area_against_quadrature():
    """The closed form against ∫ 2 √(r² − s²) ds from −r to d (chord length × ds)."""
    from scipy.integrate import quad

    r = 2.0
    for d in DEPTHS:
        expected, _ = quad(lambda s: 2.0 * math.sqrt(max(r * r - s * s, 0.0)), -r, d,
                           epsabs=1e-13, epsrel=1e-12)
        got = submerged_area(np.array([d]), np.array([r]))[0]
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12), d

def test_segment_area_is_monotone_and_bounded():
    r = 2.0
    d = np.linspace(-1.2 * r, 1.2 * r, 1001)
    a = submerged_area(d, np.full_like(d, r))
    assert np.all(np.diff(a) >= 0) and a.min() == 0 and a.max() == pytest.approx(math.pi * r * r)


def test_area_mode_on_an_inclined_table_uses_the_normal_depth():
    """A disk cut by a 25° table: F = A_sub γ_w cos α n with A_sub from the normal depth."""
    alpha = math.radians(25)
    table = PlaneTable((0.0, 0.0), 25.0)
    n = table.normal
    t = np.array([n[1], -n[0]])                              # along the table, downslope
    r, d = 1.5, 0.6
    centre = 40.0 * t + (3.0 - d) * n                        # depth d below the table at h = 3
    sim = _sim([centre], [r])
    water = WaterTable(table, _still(3.0), buoyancy="area")
    assert table.depth(sim.disks.x, 3.0)[0] == pytest.approx(d)
    # the wet part as shapely sees it: the disk minus the half-plane above the table
    disk = shapely.Point(*centre).buffer(r, quad_segs=1024)
    far = 1e3
    p0 = np.array(table.anchor) + 3.0 * n
    wet = shapely.Polygon([p0 - far * t, p0 + far * t, p0 + far * t - far * n, p0 - far * t - far * n])
    a_sub = disk.intersection(wet).area
    f = water.forces(sim)[0]
    assert np.linalg.norm(f) == pytest.approx(a_sub * GAMMA_W * math.cos(alpha), rel=2e-6)
    assert f / np.linalg.norm(f) == pytest.approx(n)


# ------------------------------------------------------------------------ force as the table rises
def _force_history(mode, r=1.0):
    """Force on one disk under a horizontal table as it rises by 4r past the disk; returns the
    table's height relative to the centre and the forces."""
    sim = _sim([(0.0, 2 * r)], [r])
    water = WaterTable(PlaneTable((0.0, 0.0), 0.0), HeightSchedule.constant_rate(1.0, 10.0),
                       d_c=None, buoyancy=mode)
    levels = np.linspace(0.0, 4 * r, 4001)
    f = []
    for h in levels:
        water.schedule = _still(float(h))
        f.append(water.forces(sim, t=0.0)[0])
    return levels - 2 * r, np.array(f)


def test_area_mode_force_is_continuous_as_the_table_crosses_a_disk():
    r = 1.0
    h, f = _force_history("area", r)
    assert np.all(f[:, 0] == 0.0)
    fy = f[:, 1]
    step = h[1] - h[0]
    # dF/dh = γ_w × chord ≤ 2 r γ_w: no jump anywhere
    assert np.max(np.abs(np.diff(fy))) <= 2 * r * GAMMA_W * step * (1 + 1e-9)
    assert fy[h <= -r].max() == 0.0
    assert fy[h >= r] == pytest.approx(math.pi * r * r * GAMMA_W)
    assert np.interp(0.0, h, fy) == pytest.approx(math.pi * r * r * GAMMA_W / 2, rel=1e-6)


def test_centre_mode_force_jumps_when_the_centre_crosses():
    r = 1.0
    h, f = _force_history("centre", r)
    fy = f[:, 1]
    jumps = np.abs(np.diff(fy))
    assert jumps.max() == pytest.approx(math.pi * r * r * GAMMA_W)
    k = int(np.argmax(jumps))
    assert h[k] <= 0.0 <= h[k + 1]
    assert np.count_nonzero(jumps) == 1


def test_a_fully_submerged_slab_gets_the_same_force_in_both_modes():
    bed = np.array([(0.0, 100.0 * math.tan(math.radians(21))), (100.0, 0.0)])
    table = PlaneTable.parallel_to(bed)
    rng = np.random.default_rng(3)
    down, up = np.array([math.cos(math.radians(21)), -math.sin(math.radians(21))]), table.normal
    r = rng.uniform(0.5, 2.0, 40)
    x = bed[0] + rng.uniform(10, 90, 40)[:, None] * down + (r + rng.uniform(0, 5, 40))[:, None] * up
    sim = _sim(x, r)
    by = {m: WaterTable(table, _still(20.0), buoyancy=m).forces(sim) for m in ("centre", "area")}
    assert by["centre"] == pytest.approx(by["area"], rel=1e-14)
    assert np.linalg.norm(by["centre"].sum(axis=0)) == pytest.approx(
        math.pi * (r**2).sum() * GAMMA_W * math.cos(math.radians(21)), rel=1e-9)


def test_masks_torque_and_switch_off_in_area_mode():
    # centre 0.5 m above a table at y = 0 with r = 1: wet bottom, dry centre
    sim = _sim([(0.0, 0.5), (10.0, 1.5), (20.0, -3.0)], [1.0, 1.0, 1.0])
    sim.add_load(water := WaterTable(PlaneTable((0.0, 0.0), 0.0), _still(0.0), d_c=5.0,
                                     buoyancy="area"))
    centre = WaterTable(PlaneTable((0.0, 0.0), 0.0), _still(0.0), buoyancy="centre")
    assert water.submerged(sim).tolist() == [True, False, True]
    assert centre.submerged(sim).tolist() == [False, False, True]
    force, torque = np.zeros((3, 2)), np.zeros(3)
    water.apply(sim, 0.0, force, torque)
    assert force[0, 1] == pytest.approx(submerged_area(np.array([-0.5]), np.array([1.0]))[0] * GAMMA_W)
    assert force[0, 1] > 0 and force[1, 1] == 0 and torque.tolist() == [0, 0, 0]
    # a partly wet disk past D_c: still below the table, no longer carrying buoyancy
    sim.disks.x[0] += (6.0, 0.0)
    force[:] = 0
    water.apply(sim, 0.1, force, torque)
    assert force[0, 1] == 0.0
    assert water.submerged(sim).tolist() == [True, False, True]
    assert water.active(sim).tolist() == [False, False, True]


def test_polyline_table_in_area_mode_uses_the_local_segment():
    poly = PolylineTable(((0, 0), (10, 0), (20, 10)))
    sim = _sim([(5.0, 2.3), (15.0, 5.0 + 2.0 - 0.4 * math.sqrt(2))], [0.7, 0.9])
    water = WaterTable(poly, _still(2.0), buoyancy="area")
    f = water.forces(sim)
    # flat segment: the table at y = 2, centre 0.3 m above
    a0 = submerged_area(np.array([-0.3]), np.array([0.7]))[0]
    assert f[0] == pytest.approx([0.0, a0 * GAMMA_W])
    # 45° segment: centre 0.4 √2 m below it vertically, d = 0.4 normal to it
    c = math.cos(math.radians(45))
    a1 = submerged_area(np.array([0.4]), np.array([0.9]))[0]
    assert f[1] == pytest.approx(a1 * GAMMA_W * c * np.array([-c, c]))


def test_the_constructor_refuses_an_unknown_mode():
    assert WaterTable(PlaneTable((0, 0), 0), _still(1.0)).buoyancy == "centre"
    with pytest.raises(InputError, match="buoyancy must be one of centre, area"):
        WaterTable(PlaneTable((0, 0), 0), _still(1.0), buoyancy="volume")


# ------------------------------------------------------------------------ the case key
def test_case_key_loads_and_reaches_the_load(tmp_path):
    quick = load_case(JIU / "quick.yaml")
    assert WaterTable.from_case(quick.case, quick.section).buoyancy == "centre"
    text = (JIU / "quick.yaml").read_text().replace("    d_c_m: 5.0\n",
                                                    "    d_c_m: 5.0\n    buoyancy: area\n")
    assert "buoyancy: area" in text
    path = tmp_path / "quick_area.yaml"
    path.write_text(text.replace("file: section.geojson", f"file: {JIU / 'section.geojson'}"))
    loaded = load_case(path)
    assert loaded.case.triggers.water_table.buoyancy == "area"
    assert loaded.case.resolved()["triggers"]["water_table"]["buoyancy"] == "area"
    assert WaterTable.from_case(loaded.case, loaded.section).buoyancy == "area"


def test_case_key_refuses_an_invalid_value():
    data = load_yaml((JIU / "quick.yaml").read_text())
    data["triggers"]["water_table"]["buoyancy"] = "volume"
    with pytest.raises(CaseError) as info:
        parse_case(data, base_dir=JIU)
    match = [p for p in info.value.problems if p.path == "triggers.water_table.buoyancy"]
    assert match, str(info.value)
    assert "volume" in match[0].message and "area" in str(info.value), str(info.value)
