"""Adaptive time steps (slidesim.time_step): the bounds, the warm start, resume, case files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slidesim.errors import InputError
from slidesim.packing import settled_pile
from slidesim.simulation import Simulation, SolverSettings
from slidesim.time_step import AdaptiveTimeStep


def test_the_step_grows_at_rest_and_follows_the_displacement_bound():
    control = AdaptiveTimeStep(dt_min=1e-3, dt_max=1e-2, displacement_fraction=0.05)
    at_rest = np.zeros((3, 2))
    dts = [1e-3]
    for _ in range(20):
        dts.append(control.choose(at_rest, r_min=0.5, dt_prev=dts[-1]))
    assert dts[1] == pytest.approx(1.25e-3) and dts[-1] == 1e-2  # × 1.25 a step, then dt_max
    fast = np.array([[0.0, -10.0], [1.0, 0.0]])
    assert control.choose(fast, 0.5, 1e-2) == pytest.approx(0.05 * 0.5 / 10.0)  # κ r_min / v
    assert control.choose(fast * 100, 0.5, 1e-2) == 1e-3  # never below dt_min


@pytest.mark.parametrize("kwargs", [dict(dt_min=0.0, dt_max=1.0), dict(dt_min=1e-3, dt_max=1e-4),
                                    dict(dt_min=1e-3, dt_max=np.inf), dict(dt_min=1e-3, dt_max=1e-2,
                                                                           growth=1.0)])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(InputError):
        AdaptiveTimeStep(**kwargs)


def _drop(control, dt=2e-4):
    """A disk dropped from 10 m onto a floor, e = 0: the largest overlap of the impact."""
    sim = Simulation(dt=dt, solver=SolverSettings(tolerance=1e-8, max_sweeps=50))
    sim.add_domain("grain", mu_s=0.5)
    sim.add_line("floor", [[-5.0, 0.0], [5.0, 0.0]])
    sim.add_disks("grain", [[0.0, 10.5]], 0.5)
    sim.time_step_control = control
    overlap, steps = 0.0, 0
    while sim.t < 2.0:
        overlap = max(overlap, sim.step().max_overlap)
        steps += 1
    return sim, overlap, steps


def test_an_impact_leaves_the_overlap_the_bound_promises():
    fixed_large, overlap_large, steps_large = _drop(None, dt=1e-2)
    sim, overlap, steps = _drop(AdaptiveTimeStep(dt_min=2e-4, dt_max=2e-2))
    v_impact = np.sqrt(2 * 9.81 * 10.0)
    # θ = 0.5: overlap ≈ (1 − θ) Δt v_impact with Δt ≤ κ r / v_impact: at most 0.5 κ r
    assert overlap <= 0.5 * 0.05 * 0.5 * 1.05
    assert overlap_large <= 0.5 * 1e-2 * v_impact * 1.05  # a fixed 10 ms step's bound ...
    assert overlap < 0.25 * overlap_large                  # ... four times larger
    small_steps = _drop(None, dt=2e-4)[2]
    assert steps < 0.5 * small_steps    # long steps in free fall and at rest, short at impact
    assert abs(sim.disks.x[0, 1] - 0.5) <= 0.5 * 0.05 * 0.5 * 1.05  # at rest on the floor
    assert abs(sim.disks.v[0, 1]) < 1e-6


def test_growing_steps_keep_a_pile_at_rest_and_its_weight_on_the_floor():
    """The warm start is scaled with the step (impulses are forces × Δt), so the floor keeps
    carrying the pile's weight while Δt grows tenfold."""
    sim = settled_pile(200, 0.8, 1.2, seed=2, mu_s=0.5, wall_mu_s=0.0, dt=2e-3,
                       solver=SolverSettings(tolerance=1e-6, max_sweeps=2000))
    sim.run(steps=200)
    weight = float(np.sum(sim.disks.mass)) * 9.81
    x0 = sim.disks.x.copy()
    sim.time_step_control = AdaptiveTimeStep(dt_min=2e-3, dt_max=2e-2)
    for _ in range(40):
        sim.step()
        floor = sim.line_resultant("floor").normal
        assert floor == pytest.approx(weight, rel=0.02)
    assert sim.dt == pytest.approx(2e-2)
    assert np.abs(sim.disks.x - x0).max() < 0.01 * 0.4  # < 1 % of r_min over the growth


def test_state_dict_carries_the_step():
    sim = _drop(AdaptiveTimeStep(dt_min=2e-4, dt_max=2e-2))[0]
    state = sim.state_dict()
    other = Simulation(dt=1e-3)
    other.add_domain("grain", mu_s=0.5)
    other.add_line("floor", [[-5.0, 0.0], [5.0, 0.0]])
    other.add_disks("grain", [[0.0, 10.5]], 0.5)
    other.load_state_dict(state)
    assert other.dt == sim.dt != 1e-3


def test_an_adaptive_run_resumes_to_the_same_result(tmp_path):
    """The step length is part of the checkpointed state: an interrupted adaptive run resumed
    from its checkpoint ends bit for bit where the uninterrupted one does."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent / "io"))
    from tiny import tiny_scene

    from slidesim.io.hdf5 import read_result
    from slidesim.run import run_scene

    def scene():
        s = tiny_scene(duration=0.6, checkpoint_every=20)
        s.sim.time_step_control = AdaptiveTimeStep(dt_min=s.sim.dt, dt_max=5 * s.sim.dt)
        return s

    whole, part = tmp_path / "whole", tmp_path / "part"
    run_scene(scene(), whole, vtk=False, progress=False, figures=False)
    run_scene(scene(), part, until=0.3, vtk=False, progress=False, figures=False)
    run_scene(scene(), part, resume=True, vtk=False, progress=False, figures=False)
    a, b = read_result(whole / "result.h5"), read_result(part / "result.h5")
    steps = np.diff(a["series/time"])
    assert steps.max() > 1.5 * steps.min()  # the step did adapt
    assert np.array_equal(a["series/time"], b["series/time"])
    assert np.array_equal(a["frames/position"][-1], b["frames/position"][-1])


def test_case_files_take_an_adaptive_step_within_the_bounds(tmp_path):
    from slidesim.case import CaseError, load_case
    from slidesim.run import time_step_control

    root = Path(__file__).resolve().parents[1] / "cases" / "jiufengershan"
    text = (root / "quick.yaml").read_text()
    (tmp_path / "section.geojson").write_text((root / "section.geojson").read_text())
    ok = text.replace("  dt_s: 4.0e-3 ", "  adaptive: {dt_max_s: 0.02}\n  dt_s: 4.0e-3 ")
    (tmp_path / "case.yaml").write_text(ok)
    control = time_step_control(load_case(tmp_path / "case.yaml").case)
    assert (control.dt_min, control.dt_max, control.displacement_fraction) == (4e-3, 0.02, 0.05)
    too_long = ok.replace("dt_max_s: 0.02", "dt_max_s: 0.05")  # bound 0.05·√(2/9.81) = 0.0226
    (tmp_path / "case.yaml").write_text(too_long)
    with pytest.raises(CaseError, match="solver.adaptive.dt_max_s.*stability bound"):
        load_case(tmp_path / "case.yaml")
