"""The run recorder: bond-breaking events, contacts with their tangential force, the water
surface and the tables it hands to result.h5."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "io"))

from slidesim.io.hdf5 import read_result  # noqa: E402


def _bonded_scene(duration: float = 0.3):
    """The tiny scene with its layers cemented to each other and to SR (the bonds break as
    the water rises and the slab moves)."""
    from tiny import tiny_scene

    scene = tiny_scene(duration=duration)
    for a, b in (("L1", "L1"), ("L2", "L2"), ("SR", "L1")):
        scene.sim.set_interaction(a, b, mu_s=0.25 if a == "SR" else 0.4, mu_r=0.05,
                                  sigma_a=100.0)
    created = scene.sim.create_bonds()
    pairs = {(int(i), int(j), int(kind)) for i, j, kind in
             zip(scene.sim.bonds.i, scene.sim.bonds.j, scene.sim.bonds.kind)}
    return scene, created, pairs


@pytest.fixture(scope="module")
def bonded(tmp_path_factory):
    from slidesim.run import run_scene

    scene, created, pairs = _bonded_scene()
    out = tmp_path_factory.mktemp("bonded")
    run_scene(scene, out, vtk=False, progress=False, figures=False)
    return read_result(out / "result.h5"), created, pairs, scene


def test_every_broken_bond_is_an_event_at_its_step(bonded):
    """The events account for every bond lost, step by step: the drop of series/n_bonds over
    each step equals the events recorded at that step's time (no disk is removed here)."""
    res, created, _, _ = bonded
    tb = res["events/bond_break_time"]
    n_bonds = res["series/n_bonds"].astype(int)
    assert created > 10 and 0 < len(tb) == created - n_bonds[-1]
    drops = -np.diff(np.concatenate([[created], n_bonds]))
    per_step = np.array([np.count_nonzero(tb == t) for t in res["series/time"]])
    np.testing.assert_array_equal(per_step, drops)


def test_events_name_bonded_pairs_and_lie_where_they_broke(bonded):
    from slidesim.state import DISK_DISK

    res, _, pairs, scene = bonded
    disk, other = res["events/bond_break_disk"], res["events/bond_break_other"]
    line = res["events/bond_break_line"]
    dd = {(min(i, j), max(i, j)) for i, j, kind in pairs if kind == DISK_DISK}
    on_line = other < 0
    assert on_line.any() and (~on_line).any()
    assert all((min(a, b), max(a, b)) in dd for a, b in zip(disk[~on_line], other[~on_line]))
    assert np.all(line[~on_line] == -1)
    assert np.all(np.array(res.line_names)[line[on_line]] == "SR")  # only SR is cemented
    # a line bond broke on SR: its point lies on the line (to rounding)
    sr = res["section/lines/SR"]
    d = sr[1] - sr[0]
    normal = np.array([-d[1], d[0]]) / np.hypot(*d)
    off_line = (res["events/bond_break_position"][on_line] - sr[0]) @ normal
    np.testing.assert_allclose(off_line, 0.0, atol=1e-9)


def test_events_survive_a_resume(bonded, tmp_path):
    """Interrupted at 0.15 s and resumed: the same events as the uninterrupted run (the
    recorder's bond list travels in the checkpoint)."""
    from slidesim.run import run_scene

    res, *_ = bonded
    scene, *_ = _bonded_scene()
    scene.settings.checkpoint_every = 10
    run_scene(scene, tmp_path, until=0.15, vtk=False, progress=False, figures=False)
    scene, *_ = _bonded_scene()
    run_scene(scene, tmp_path, resume=True, vtk=False, progress=False, figures=False)
    again = read_result(tmp_path / "result.h5")
    for key in ("time", "disk", "other", "line"):
        np.testing.assert_array_equal(again[f"events/bond_break_{key}"],
                                      res[f"events/bond_break_{key}"])


def test_water_surface_is_at_the_water_level(bonded):
    """The recorded surface is parallel to SR, at the frame's water level above it."""
    res = bonded[0]
    sr = res["section/lines/SR"]
    d = (sr[1] - sr[0]) / np.hypot(*(sr[1] - sr[0]))
    normal = np.array([-d[1], d[0]]) * np.sign(d[0])  # upward
    for k in range(len(res["frames/time"])):
        surface = res["frames/water_table"][k]
        assert surface.shape == (2, 2)
        heights = (surface - sr[1]) @ normal
        np.testing.assert_allclose(heights, res["frames/water_level"][k], atol=1e-9)


def test_tables_hold_the_simulation_materials(bonded):
    res = bonded[0]
    a, b = res["materials/group_a"], res["materials/group_b"]
    sigma = dict(zip(zip(a, b), res["materials/sigma_a"]))
    assert sigma[("L1", "L1")] == 100.0 and sigma[("L1", "SR")] == 100.0
    assert sigma[("L1", "L2")] == 0.0  # different domains: no cement (SPEC §3)
    assert ("SR", "BF") not in sigma  # line–line pairs never touch
    # densities from the disks' masses: tiny.py uses the default density
    density = res["disks/domain_density"]
    assert np.all(density > 1000) and np.isclose(density[0], density[1], rtol=1e-12)


def test_submerged_outputs_count_only_disks_carrying_buoyancy(tmp_path):
    """frames/submerged and series/n_submerged are the disks whose buoyancy is on: a disk below
    the table but switched off past D_c is not counted (the registry: "carries buoyancy")."""
    from tiny import tiny_scene

    from slidesim.run import run_scene

    scene = tiny_scene(duration=0.4)
    scene.water.d_c = 1e-3  # the settling slab creeps past this at once
    run_scene(scene, tmp_path, vtk=False, progress=False, figures=False)
    res = read_result(tmp_path / "result.h5")
    sim, water = scene.sim, scene.water
    below = water.submerged(sim)
    carrying = water.active(sim)
    assert np.count_nonzero(below & ~carrying) > 0, "the test needs switched-off disks below"
    np.testing.assert_array_equal(res["frames/submerged"][-1].astype(bool), carrying)
    assert res["series/n_submerged"][-1] == np.count_nonzero(carrying)
