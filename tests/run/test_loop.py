"""The run loop and a removal of disks during a run: the recorder and every load with per-disk
state follow through :meth:`Simulation.on_remove_disks` and ``remap``, and the loop replaces no
attribute of the Simulation (the recorder used to follow by a patched ``sim.remove_disks``)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "io"))

from slidesim.io.hdf5 import read_result  # noqa: E402
from slidesim.loads.base import DiskForces  # noqa: E402
from slidesim.loads.line_strength import LineStrength  # noqa: E402

REMOVE_AT_STEP = 75
"""The hook removes the three highest disks before this step (t = 0.15 s, between the frames
at 0.1 and 0.2 s)."""


def _shadowed(sim) -> list[str]:
    """Instance attributes of ``sim`` that hide an attribute of its class (a patched method)."""
    return sorted(name for name in vars(sim) if hasattr(type(sim), name))


def _class_attributes(sim) -> dict:
    return {name: getattr(type(sim), name) for name in dir(type(sim)) if not name.startswith("__")}


@pytest.fixture(scope="module")
def removal_run(tmp_path_factory):
    """The tiny scene, run with a hook that removes its three highest disks at one step and
    checks, at every step, that each follower's per-disk arrays fit the current disks."""
    from tiny import tiny_scene

    from slidesim.run import run_scene

    scene = tiny_scene(duration=0.26)
    sim = scene.sim
    radius_at_start = sim.disks.r.copy()  # random radii: they name the disks
    removed = np.sort(np.argsort(sim.disks.x[:, 1])[-3:])
    followed = np.array([1, 20, removed[-1]])  # the last is removed
    forces = DiskForces(followed, force=np.zeros((3, 2)), torque=np.zeros(3))  # no force
    sim.add_load(forces)
    strength = next(m for m in sim.contact_modifiers if isinstance(m, LineStrength))
    class_attributes_before = _class_attributes(sim)
    seen = {"steps": 0, "shadowed": [], "listeners": [], "misaligned": []}

    def hook(s) -> None:
        if seen["steps"] == REMOVE_AT_STEP:
            mask = np.zeros(s.disks.n, bool)
            mask[removed] = True
            assert s.remove_disks(mask) == 3
        seen["steps"] += 1
        seen["shadowed"].extend(_shadowed(s))
        seen["listeners"].append(len(s.removal_listeners))
        n = s.disks.n
        sizes = {"water.switched_off": len(scene.water.switched_off),
                 "strength.weakened_latch": len(strength.weakened_latch),
                 "strength.switch_time": len(strength.switch_time)}
        seen["misaligned"].extend(f"{k} {v} ≠ {n}" for k, v in sizes.items()
                                  if seen["steps"] > 1 and v != n)

    scene.hooks.append(hook)
    out = tmp_path_factory.mktemp("removal")
    run_scene(scene, out, vtk=False, progress=False, figures=False)
    return {"scene": scene, "res": read_result(out / "result.h5"), "seen": seen,
            "radius_at_start": radius_at_start, "removed": removed, "forces": forces,
            "class_attributes_before": class_attributes_before}


def test_a_removal_keeps_every_follower_aligned(removal_run):
    run = removal_run
    sim, seen, r0 = run["scene"].sim, run["seen"], run["radius_at_start"]
    assert seen["steps"] > REMOVE_AT_STEP + 5 and sim.disks.n == len(r0) - 3
    assert seen["misaligned"] == []
    # DiskForces: the indices still name the same disks, the removed one dropped
    assert run["forces"].indices.tolist() == [1, 20 - int(np.sum(run["removed"] < 20))]
    np.testing.assert_array_equal(sim.disks.r[run["forces"].indices], r0[[1, 20]])
    assert run["forces"].force.shape == (2, 2) and run["forces"].torque.shape == (2,)


def test_the_recorder_follows_the_removal(removal_run):
    run = removal_run
    sim, res, r0 = run["scene"].sim, run["res"], run["radius_at_start"]
    survivors = np.setdiff1d(np.arange(len(r0)), run["removed"])
    np.testing.assert_array_equal(res["disks/radius"], r0)
    position = res["frames/position"]
    after = res["frames/time"] > REMOVE_AT_STEP * sim.dt
    assert after.sum() >= 2 and (~after).sum() >= 2
    assert np.isnan(position[after][:, run["removed"]]).all()
    assert np.isfinite(position[:, survivors]).all()
    assert np.isfinite(position[~after]).all()
    np.testing.assert_array_equal(position[-1][survivors], sim.disks.x)  # the closing frame


def test_the_loop_replaces_no_attribute_of_the_simulation(removal_run):
    run = removal_run
    sim, seen = run["scene"].sim, run["seen"]
    assert seen["shadowed"] == [] and _shadowed(sim) == []
    assert "remove_disks" not in vars(sim)
    assert _class_attributes(sim) == run["class_attributes_before"]
    assert set(seen["listeners"]) == {1}  # the recorder, during the run
    assert sim.removal_listeners == []    # and only then
