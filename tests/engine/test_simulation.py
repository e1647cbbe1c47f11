"""The Simulation API: input errors, bonds, driven lines, periodicity, checkpoints, reporting."""

import math
import warnings

import numpy as np
import pytest

from slidesim.errors import InputError, SolverDivergedError, SolverNotConvergedError
from slidesim.interactions import Interaction
from slidesim.loads.base import DiskForces
from slidesim.simulation import Simulation, SolverSettings
from slidesim.state import DISK_DISK


def two_disk_sim(sigma_a=1e4, gravity=None, dt=1e-3, **kw):
    sim = Simulation(dt=dt, gravity=gravity, solver=SolverSettings(tolerance=1e-10, max_sweeps=200))
    sim.add_domain("rock", mu_s=0.5, sigma_a=sigma_a, **kw)
    sim.add_disks("rock", x=[(0.0, 0.0), (1.0, 0.0)], r=0.5)
    return sim


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs, field", [
    ({"dt": -1e-3}, "dt"), ({"dt": 1e-3, "theta": 0.3}, "theta"),
])
def test_bad_simulation_arguments_name_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        Simulation(**kwargs)


def test_bad_interaction_and_names():
    with pytest.raises(ValueError, match="mu_s"):
        Interaction(mu_s=-0.1)
    with pytest.raises(ValueError, match="restitution_n"):
        Interaction(restitution_n=1.5)
    sim = Simulation(dt=1e-3)
    sim.add_domain("sand")
    with pytest.raises(KeyError, match="unknown domain or line 'sandd'.*sand"):
        sim.add_disks("sandd", x=[(0, 0)], r=1.0)
    with pytest.raises(InputError, match="radii"):
        sim.add_disks("sand", x=[(0, 0)], r=-1.0)
    with pytest.raises(InputError, match="≥ 2"):
        sim.add_line("floor", [(0, 0)])
    sim.add_line("wall", [(0, 0), (1, 0)])
    with pytest.raises(InputError, match="mass"):
        sim.drive_line("wall", force=(0, -1), free_axes=(False, True))
    with pytest.raises(KeyError, match="unknown line 'wal'"):
        sim.drive_line("wal")
    with pytest.raises(InputError, match="tolerance"):
        SolverSettings(tolerance=0)


# ------------------------------------------------------------------------------ bonds
def test_bonds_form_within_a_domain_only():
    sim = Simulation(dt=1e-3)
    sim.add_domain("a", sigma_a=1e4)
    sim.add_domain("b", sigma_a=1e4)
    sim.add_disks("a", x=[(0.0, 0.0), (1.005, 0.0)], r=0.5)  # gap 0.005 < 0.02 ℓ = 0.02
    sim.add_disks("b", x=[(2.01, 0.0)], r=0.5)  # touches the second disk, another domain
    sim.add_disks("a", x=[(0.0, 1.05)], r=0.5)  # gap 0.05 > 0.02: no bond
    assert sim.create_bonds() == 1
    assert (sim.bonds.i[0], sim.bonds.j[0]) == (0, 1)
    assert sim.bonds.length[0] == pytest.approx(1.0)
    assert sim.bonds.strength[0] == pytest.approx(1e4)
    assert sim.create_bonds() == 0  # idempotent


def test_bond_breaks_in_traction_at_the_ellipse():
    """Pull two bonded disks apart with more than f_a: the bond holds the pair until the
    material points separate by ε_n ℓ, then breaks irreversibly."""
    sim = two_disk_sim(sigma_a=1e4)
    sim.create_bonds()
    f_a = 1e4 * 1.0
    # opposite pulls of 1.5 f_a on the two free disks: the bond would have to carry 1.5 f_a
    sim.add_load(DiskForces([1], force=(1.5 * f_a, 0.0)))
    sim.add_load(DiskForces([0], force=(-1.5 * f_a, 0.0)))
    gaps = []
    while sim.bonds.n and sim.t < 2.0:
        sim.step()
        gaps.append(np.linalg.norm(sim.disks.x[1] - sim.disks.x[0]) - 1.0)
    assert sim.bonds.n == 0
    eps_l = 0.02 * 1.0
    step_travel = abs(gaps[-1] - gaps[-2])
    assert gaps[-2] <= eps_l + 1e-12 < gaps[-1] + step_travel
    # once broken it stays broken, even when pushed back into contact
    sim.loads[-2].force = np.array([-1.5 * f_a, 0.0])
    sim.loads[-1].force = np.array([1.5 * f_a, 0.0])
    sim.run(duration=0.5)
    assert sim.bonds.n == 0


def test_bond_holds_below_threshold():
    sim = two_disk_sim(sigma_a=1e4)
    sim.create_bonds()
    sim.add_load(DiskForces([1], force=(0.9e4, 0.0)))
    sim.run(duration=0.5)
    assert sim.bonds.n == 1
    # both disks are free: the pair accelerates together and the bond carries half the pull
    assert sim.contact_forces()[0, 0] == pytest.approx(-0.45e4, rel=1e-6)


def test_bond_breaks_in_shear():
    sim = two_disk_sim(sigma_a=1e4, gravity=None)
    sim.create_bonds()
    sim.add_load(DiskForces([1], force=(0.0, 5e4)))
    sim.add_load(DiskForces([0], force=(0.0, -5e4)))
    sim.run(duration=1.0, until=lambda s: s.bonds.n == 0)
    assert sim.bonds.n == 0


# ------------------------------------------------------------------------------ lines
def test_force_driven_wall_presses_a_disk_onto_the_floor():
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-10))
    sim.add_domain("grain", mu_s=0.3)
    sim.add_line("floor", [(-2, 0), (2, 0)])
    sim.add_line("top", [(2, 1.0), (-2, 1.0)])  # left normal points down, into the box
    sim.add_disks("grain", x=[(0.0, 0.5)], r=0.5)
    push = 1e5
    sim.drive_line("top", force=(0.0, -push), mass=1e3, free_axes=(False, True))
    sim.run(duration=0.5)
    weight = sim.disks.mass[0] * 9.81
    assert sim.line_resultant("floor").normal == pytest.approx(push + weight, rel=1e-6)
    assert sim.line_resultant("top").normal == pytest.approx(push, rel=1e-6)
    assert abs(sim.lines.v[1, 1]) < 1e-8


def test_velocity_driven_wall_moves_exactly():
    sim = Simulation(dt=1e-2, gravity=None)
    sim.add_domain("g")
    sim.add_line("piston", [(0, 0), (0, 1)])
    sim.add_disks("g", x=[(5.0, 0.5)], r=0.5)
    sim.drive_line("piston", velocity=lambda t: (0.5, 0.0))
    sim.run(steps=100)
    assert sim.lines.displacement[0] == pytest.approx([0.5, 0.0])
    assert sim.segments.a[0] == pytest.approx([0.5, 0.0])


# ------------------------------------------------------------------------------ periodic
def test_periodic_box_wraps_positions_and_contacts():
    sim = Simulation(dt=1e-3, gravity=None, periodic_x=(0.0, 10.0))
    sim.add_domain("g", mu_s=0.0)
    sim.add_disks("g", x=[(9.9, 1.0), (1.5, 1.0)], r=0.5, v=[(2.0, 0.0), (0.0, 0.0)])
    sim.run(duration=1.0)
    assert np.all((sim.disks.x[:, 0] >= 0) & (sim.disks.x[:, 0] < 10))
    # disk 0 crosses x = 10 and hits disk 1 through the boundary: plastic impact shares p
    assert sim.disks.v[:, 0] == pytest.approx([1.0, 1.0], rel=1e-6)


# ------------------------------------------------------------------------------ reporting
def pile(max_sweeps=1000, **solver):
    from slidesim.packing import settled_pile

    return settled_pile(150, 0.8, 1.2, mu_s=0.5, dt=2e-3,
                        solver=SolverSettings(max_sweeps=max_sweeps, **solver))


def test_nonconvergence_is_counted_and_warned():
    sim = pile(max_sweeps=1, min_sweeps=1, tolerance=1e-12)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        sim.run(steps=20)
    assert sim.nonconverged_steps > 0
    assert not sim.history_arrays()["converged"].all()


def test_nonconvergence_can_raise():
    sim = pile(max_sweeps=1, min_sweeps=1, tolerance=1e-12, on_nonconvergence="raise")
    with pytest.raises(SolverNotConvergedError, match="max_sweeps"):
        sim.run(steps=20)


def test_divergence_is_reported_not_silent():
    sim = two_disk_sim(sigma_a=0.0)
    sim.add_load(DiskForces([0], force=(1e12, 0.0)))
    with pytest.raises(SolverDivergedError, match="reduce dt"):
        sim.run(steps=10)
    sim = two_disk_sim(sigma_a=0.0)
    sim.add_load(DiskForces([0], force=(np.nan, 0.0)))
    with pytest.raises(SolverDivergedError, match="non-finite"):
        sim.run(steps=2)


def test_step_statistics_and_effective_forces():
    sim = pile()
    stats = sim.run(duration=0.4)
    assert stats.n_contacts >= stats.n_active > 0
    assert stats.sweeps >= 1 and stats.converged
    forces = sim.contact_forces()
    assert np.all(forces[:, 0] >= 0)  # no bonds: compressive only
    assert np.all(np.abs(forces[:, 1]) <= 0.5 * forces[:, 0] * (1 + 1e-9) + 1e-9)
    history = sim.history_arrays()
    assert len(history["sweeps"]) == sim.n_steps


# ------------------------------------------------------------------------------ restart
def test_checkpoint_resume_is_bit_identical_and_runs_are_deterministic():
    a = pile()
    a.run(steps=60)
    saved = a.state_dict()
    a.run(steps=60)
    b = pile()
    b.run(steps=60)
    b.load_state_dict(saved)
    b.run(steps=60)
    assert np.array_equal(a.disks.x, b.disks.x)
    assert np.array_equal(a.contacts.impulse, b.contacts.impulse)
    c = pile()
    c.run(steps=120)
    assert np.array_equal(a.disks.x, c.disks.x)


def test_remove_disks_keeps_bonds_and_loads_consistent():
    sim = Simulation(dt=1e-3, gravity=None)
    sim.add_domain("g", sigma_a=1e4)
    sim.add_disks("g", x=[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)], r=0.5)
    sim.create_bonds()
    assert sim.bonds.n == 3
    load = DiskForces([3], force=(1.0, 0.0))
    sim.add_load(load)
    sim.step()
    assert sim.remove_disks([False, True, False, False]) == 1
    assert sim.disks.n == 3
    assert sim.bonds.n == 1 and (sim.bonds.i[0], sim.bonds.j[0]) == (1, 2)
    assert load.indices.tolist() == [2]
    sim.run(steps=5)
    assert sim.bonds.n == 1


def test_removal_listeners_receive_the_remap_and_unregister():
    sim = Simulation(dt=1e-3, gravity=None)
    sim.add_domain("g")
    sim.add_disks("g", x=[(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (6.0, 0.0)], r=0.5)
    calls_a, calls_b = [], []
    stop_a = sim.on_remove_disks(lambda new_index: calls_a.append(new_index.tolist()))
    sim.on_remove_disks(lambda new_index: calls_b.append(new_index.tolist()))
    assert sim.remove_disks([False, True, False, True]) == 2
    assert calls_a == calls_b == [[0, -1, 1, -1]]
    assert sim.remove_disks([False, False]) == 0  # nothing removed: nobody called
    stop_a()
    stop_a()  # a second call is harmless
    sim.remove_disks([True, False])
    assert calls_a == [[0, -1, 1, -1]] and calls_b == [[0, -1, 1, -1], [-1, 0]]
    assert len(sim.removal_listeners) == 1
    assert "remove_disks" not in vars(sim)


def test_the_on_remove_disks_example_runs():
    import doctest

    examples = doctest.DocTestFinder().find(Simulation.on_remove_disks, "on_remove_disks",
                                           globs={"Simulation": Simulation})
    runner = doctest.DocTestRunner()
    for example in examples:
        runner.run(example)
    result = runner.summarize(verbose=False)
    assert result.attempted >= 8 and result.failed == 0


def _propped_scene():
    """A disk pushed to +x against a wall ``prop`` on a floor, and a second disk cemented to a
    ``shelf`` added after the prop (its segment and group renumber when the prop goes)."""
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-8, max_sweeps=200))
    sim.add_line("floor", [(-5.0, 0.0), (5.0, 0.0)])
    sim.add_line("prop", [(0.5, 0.0), (0.5, 2.0)])
    sim.add_line("shelf", [(9.0, 0.0), (11.0, 0.0)])
    sim.add_domain("g", mu_s=0.0)
    for line in ("floor", "prop"):
        sim.set_interaction("g", line, mu_s=0.0)
    sim.set_interaction("g", "shelf", mu_s=0.5, sigma_a=1e4)
    sim.add_disks("g", x=[(0.0, 0.5), (10.0, 0.5)], r=0.5)
    sim.add_load(DiskForces([0], force=(2e5, 0.0)))  # ≈ 100 m/s² on the 2 t disk
    sim.create_bonds()
    sim.run(steps=20)
    return sim


def test_remove_line_frees_what_it_held_and_keeps_the_rest():
    sim = _propped_scene()
    assert sim.bonds.n == 1 and abs(sim.disks.v[0, 0]) < 1e-6  # held by the prop
    impulse_on_shelf = sim.contacts.impulse[sim.contacts.i == 1].copy()
    sim.remove_line("prop")
    assert sim.lines.names == ["floor", "shelf"] and sim.segments.body.tolist() == [0, 1]
    assert sim.table.names == ["floor", "shelf", "g"] and set(sim.disks.group) == {2}
    assert sim.bonds.n == 1 and sim.bonds.j[0] == 1  # the shelf's segment, renumbered
    np.testing.assert_array_equal(sim.contacts.impulse[sim.contacts.i == 1], impulse_on_shelf)
    assert len(sim.drivers) == 2 and sim.segment_force.shape == (2, 2)
    sim.run(steps=50)
    assert sim.disks.x[0, 0] > 0.1  # 0.5 a t² = 0.12 m: nothing holds it any more
    assert sim.bonds.n == 1 and np.linalg.norm(sim.disks.v[1]) < 1e-6
    sim.add_line("prop", [(0.5, 0.0), (0.5, 2.0)])  # the name is free again


def test_remove_line_refuses_a_line_with_a_strength_attached():
    from slidesim.loads.line_strength import LineStrength

    sim = _propped_scene()
    LineStrength("floor", residual_mu_s=0.1).attach(sim)
    with pytest.raises(InputError, match="LineStrength acts on this line"):
        sim.remove_line("floor")
    with pytest.raises(KeyError, match="unknown line"):
        sim.remove_line("nowhere")


def test_walls_stay_effective_after_moving_along_a_periodic_box():
    """A wall that has slid by more than its overhang still holds the disks (periodic images)."""
    sim = Simulation(dt=5e-3, gravity=None, periodic_x=(0.0, 20.0))
    sim.add_domain("g")
    sim.add_line("top", [(24.0, 10.0), (-4.0, 10.0)])
    sim.drive_line("top", velocity=(2.0, 0.0))
    sim.add_disks("g", x=[(1.0, 9.0)], r=0.5, v=[(0.0, 5.0)])
    sim.run(steps=1000)
    assert sim.segments.a[0, 0] == pytest.approx(34.0)
    # at rest under the wall; the impact step leaves the θ-scheme's overlap (1 − θ) Δt u⁻
    assert abs(sim.disks.v[0, 1]) < 1e-9
    assert sim.disks.x[0, 1] <= 9.5 + 0.5 * 5e-3 * 5.0 + 1e-9


# ------------------------------------------------------------------------------ over-relaxation
def column_step(relaxation, height=40, tolerance=1e-9, measure="mean_impulse_change"):
    """One step of a column of ``height`` touching unit disks on a floor, from rest, without
    warm start; returns (sweeps, the normal forces from the bottom contact up, the sim)."""
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=tolerance, max_sweeps=100000,
                                                    relaxation=relaxation, measure=measure))
    sim.add_domain("rock", mu_s=0.5)
    sim.add_line("floor", [(-5.0, 0.0), (5.0, 0.0)])
    sim.add_disks("rock", x=[(0.0, 1.0 + 2.0 * k) for k in range(height)], r=1.0)
    stats = sim.run(steps=1)
    forces = sim.contact_forces()[:, 0]
    below = np.array([min(sim.contacts.i[c], sim.contacts.j[c])
                      if sim.contacts.kind[c] == DISK_DISK else -1 for c in range(sim.contacts.n)])
    return stats.sweeps, forces[np.argsort(below)], sim


def test_over_relaxation_reaches_the_same_static_forces_in_fewer_sweeps():
    """A column at rest: the contact under disk k carries the weight of the disks above it,
    (height − k) m g (θ-method impulses over Δt, the tolerance 1e-9 bounds the error).
    Projected SOR with ω = 1.5 must reach the same forces, in under half the sweeps of plain
    Gauss–Seidel (for a chain its error decays like a Laplacian's: O(n²) sweeps at ω = 1)."""
    sweeps_gs, forces_gs, _ = column_step(1.0)
    sweeps_sor, forces_sor, _ = column_step(1.5)
    weight = math.pi * 1.0 * 2600.0 * 9.81 * np.arange(40, 0, -1)
    assert np.allclose(forces_gs, weight, rtol=1e-5)
    assert np.allclose(forces_sor, weight, rtol=1e-5)
    assert sweeps_sor < 0.5 * sweeps_gs


def test_relaxation_outside_zero_two_is_refused():
    for bad in (0.0, 2.0, -1.0):
        with pytest.raises(InputError, match="relaxation"):
            SolverSettings(relaxation=bad)


def test_velocity_measure_bounds_the_velocity_left_by_the_solver():
    """With measure max_velocity_change the tolerance is a speed (m/s): the column, at rest
    once solved, keeps velocities of the order of the tolerance, not of g Δt (9.8e-3 m/s),
    and the tighter tolerance takes more sweeps. Bound: one tolerance per contact of the
    40-contact chain (measured: 12 tolerances)."""
    loose, _, loose_sim = column_step(1.0, tolerance=1e-6, measure="max_velocity_change")
    tight, forces, tight_sim = column_step(1.0, tolerance=1e-8, measure="max_velocity_change")
    for sim, tolerance in ((loose_sim, 1e-6), (tight_sim, 1e-8)):
        assert np.abs(sim.disks.v).max() < 40 * tolerance
    assert tight > loose
    # the forces are off by the velocity error over g Δt: 40 × 1e-8 / 9.81e-3 = 4.1e-5
    assert np.allclose(forces, math.pi * 2600.0 * 9.81 * np.arange(40, 0, -1), rtol=4.1e-5)


# ------------------------------------------------------------------ add_disks input checks
def _one_domain():
    sim = Simulation(dt=1e-3)
    sim.add_domain("A", mu_s=0.3)
    return sim


def test_add_disks_takes_a_density_per_disk():
    sim = _one_domain()
    sim.add_disks("A", [[0.0, 0.0], [3.0, 0.0]], 0.5, density=np.array([2000.0, 3000.0]))
    np.testing.assert_allclose(sim.disks.mass, np.pi * 0.25 * np.array([2000.0, 3000.0]))


@pytest.mark.parametrize("kwargs, words", [
    (dict(x=[[0.0, np.nan]], r=0.5), "centres x: item 0 has a non-finite"),
    (dict(x=[[0.0, 0.0], [np.inf, 1.0]], r=0.5), "centres x: item 1 has a non-finite"),
    (dict(x=[[0.0, 0.0]], r=0.5, density=np.inf), "density: item 0 has a non-finite"),
    (dict(x=[[0.0, 0.0]], r=0.5, density=-1.0), "density of disk 0 is -1"),
    (dict(x=[[0.0, 0.0]], r=[0.5, 0.6]), "radii r:"),
    (dict(x=[[0.0, 0.0]], r=0.5, v=[np.nan, 0.0]), "velocities v: item 0"),
    (dict(x="corner", r=0.5), "centres x:"),
])
def test_add_disks_refuses_bad_arrays_where_they_enter(kwargs, words):
    sim = _one_domain()
    with pytest.raises(InputError, match=words):
        sim.add_disks("A", **kwargs)
    assert sim.disks.n == 0  # nothing half-added


@pytest.mark.parametrize("make, words", [
    (lambda: Simulation(dt=1e-3, gravity=(0.0, np.nan)), "gravity"),
    (lambda: Simulation(dt=1e-3).add_line("L", [[0.0, 0.0], [np.inf, 1.0]]), "line 'L': points"),
    (lambda: Simulation(dt=np.nan), "dt = nan"),
    (lambda: SolverSettings(tolerance=np.inf), "tolerance"),
])
def test_api_numbers_are_finite_where_they_enter(make, words):
    with pytest.raises((InputError, ValueError), match=words):
        make()
