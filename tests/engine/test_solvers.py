"""The contact solvers side by side: serial Gauss–Seidel (the reference), coloured Gauss–Seidel
on all cores, MPRGP projected conjugate gradient. Same local laws, so the same answers to the
tolerance; the parallel ones give the same bits for any thread count."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numba
import numpy as np
import pytest

from slidesim.case import SolverSpec
from slidesim.engine import coloured_gs, domain_gs
from slidesim.errors import InputError
from slidesim.packing import settled_pile
from slidesim.simulation import Simulation, SolverSettings
from slidesim.state import DISK_DISK

G = 9.81
METHODS = ("gauss_seidel", "coloured_gauss_seidel", "domain_gauss_seidel", "mprgp")


def velocity_solver(method: str, tolerance: float = 1e-7, max_sweeps: int = 20000):
    return SolverSettings(tolerance=tolerance, max_sweeps=max_sweeps,
                          measure="max_velocity_change", method=method)


@pytest.fixture(scope="module")
def bonded_pile():
    """A settled 300-disk pile with rolling friction and cemented bonds (every law active),
    its state after settling, and its weight (N)."""
    sim = settled_pile(300, mu_s=0.4, mu_r=0.1, sigma_a=2e4, wall_mu_s=0.0, dt=1e-3,
                       solver=SolverSettings(tolerance=1e-3, max_sweeps=2000), settle_steps=60)
    return sim, sim.state_dict(), float(sim.disks.mass.sum()) * G


def run_from(sim, state, settings, steps):
    sim.load_state_dict(state)
    sim.solver = settings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = [sim.step() for _ in range(steps)]
    return rows


def test_colouring_gives_no_colour_two_contacts_on_one_disk(bonded_pile):
    sim, state, _ = bonded_pile
    sim.load_state_dict(state)
    run_from(sim, state, velocity_solver("gauss_seidel", 1e-3), 1)
    c = sim.contacts
    active = np.ones(c.n, np.bool_)
    order, ptr = coloured_gs.colour_contacts(c.i, c.j, c.kind, active, sim.segments.body,
                                             sim.lines.inv_mass, sim.disks.n)
    assert sorted(order) == list(range(c.n))  # every contact once
    for k in range(len(ptr) - 2):  # the colours, not the serial tail
        members = order[ptr[k]:ptr[k + 1]]
        disks = np.concatenate([c.i[members], c.j[members][c.kind[members] == DISK_DISK]])
        assert len(np.unique(disks)) == len(disks), f"colour {k} has two contacts on a disk"
    assert ptr[-1] - ptr[-2] == 0  # walls are imposed (no mass): nothing serial here
    assert len(ptr) - 2 == coloured_gs.MAX_COLOURS


def test_contacts_on_a_moving_line_are_solved_serially():
    sim = Simulation(dt=1e-3, solver=velocity_solver("coloured_gauss_seidel"))
    sim.add_domain("grains", mu_s=0.3)
    sim.add_line("floor", [(-5.0, 0.0), (5.0, 0.0)])
    sim.add_line("piston", [(5.0, 2.0), (-5.0, 2.0)])
    sim.drive_line("piston", force=(0.0, -1e4), mass=100.0, free_axes=(False, True))
    sim.set_interaction("grains", "floor", mu_s=0.3)
    sim.set_interaction("grains", "piston", mu_s=0.3)
    sim.add_disks("grains", x=np.column_stack([np.linspace(-4, 4, 5), np.full(5, 1.0)]), r=1.0)
    sim.step()
    c = sim.contacts
    order, ptr = coloured_gs.colour_contacts(c.i, c.j, c.kind, np.ones(c.n, np.bool_),
                                             sim.segments.body, sim.lines.inv_mass, sim.disks.n)
    tail = order[ptr[-2]:ptr[-1]]
    line_body = np.where(c.kind != DISK_DISK, sim.segments.body[np.where(c.kind != DISK_DISK, c.j, 0)], -1)
    on_piston = np.flatnonzero(line_body == sim.lines.names.index("piston"))
    assert len(on_piston) == 5 and set(tail) == set(on_piston)
    # the two-slab order puts them at its interface, beside the pairs across the cut
    domain = domain_gs.disk_domains(sim.disks.x, 2)
    order, ptr = domain_gs.domain_contacts(c.i, c.j, c.kind, np.ones(c.n, np.bool_),
                                           sim.segments.body, sim.lines.inv_mass, domain, 2)
    interface = set(order[ptr[-2]:ptr[-1]].tolist())
    assert set(on_piston.tolist()) <= interface
    for k in interface - set(on_piston.tolist()):
        assert c.kind[k] == DISK_DISK and domain[c.i[k]] != domain[c.j[k]]


@pytest.mark.parametrize("method", ["coloured_gauss_seidel", "domain_gauss_seidel", "mprgp"])
def test_parallel_solvers_give_the_same_bits_for_any_thread_count(bonded_pile, method):
    sim, state, _ = bonded_pile
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only on this machine")
    results = []
    before = numba.get_num_threads()
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            rows = run_from(sim, state, velocity_solver(method, 1e-6), 5)
            results.append((sim.disks.x.copy(), sim.disks.v.copy(), sim.contacts.impulse.copy(),
                            [r.sweeps for r in rows]))
    finally:
        numba.set_num_threads(before)
    (x1, v1, p1, s1), (x2, v2, p2, s2) = results
    assert s1 == s2
    assert np.array_equal(x1, x2) and np.array_equal(v1, v2) and np.array_equal(p1, p2)


@pytest.mark.parametrize("method", ["coloured_gauss_seidel", "domain_gauss_seidel", "mprgp"])
def test_every_solver_meets_the_same_laws_and_floor_load(bonded_pile, method):
    """At 1e-7 m/s the floor load of the three solvers agrees to 0.1 % (the difference a
    velocity residual of 1e-7 m/s allows on a 300-disk pile is ≈ 1e-6 of the weight; the rest
    is the pile's own slow motion over the steps, the same for all); every contact meets
    N ≥ −N_a, |T| ≤ μ_s (N + N_a), |S| ≤ μ_r ℓ (N + N_a)."""
    sim, state, weight = bonded_pile
    run_from(sim, state, velocity_solver("gauss_seidel"), 5)
    floor_ref = sim.line_resultant("floor").normal
    rows = run_from(sim, state, velocity_solver(method), 5)
    assert all(r.converged for r in rows)
    floor = sim.line_resultant("floor").normal
    assert abs(floor - floor_ref) < 1e-3 * weight
    c = sim.contacts
    bonded = c.bond >= 0
    n_a = np.zeros(c.n)
    n_a[bonded] = sim.bonds.strength[c.bond[bonded]] * sim.dt
    n, t, s = c.impulse.T
    ell = np.where(c.kind == DISK_DISK, sim.disks.r[c.i] + sim.disks.r[np.where(c.kind == DISK_DISK, c.j, 0)],
                   sim.disks.r[c.i])
    slack = 1e-9 * weight * sim.dt
    assert np.all(n >= -n_a - slack)
    assert np.all(np.abs(t) <= c.mu_s * (n + n_a) + slack)
    assert np.all(np.abs(s) <= c.mu_r * ell * (n + n_a) + slack)
    assert bonded.any() and c.mu_r.max() > 0


def test_mprgp_carries_a_column_in_far_fewer_products_than_gauss_seidel_has_sweeps():
    """A frictionless 60-disk column from rest, cold: the floor carries the 60 weights. GS
    needs O(n²) sweeps to carry the weight down the chain; conjugate gradients O(n)."""
    n, r = 60, 0.5
    counts = {}
    for method in ("gauss_seidel", "mprgp"):
        sim = Simulation(dt=1e-3, solver=velocity_solver(method, 1e-8, 50000))
        sim.add_domain("grains", mu_s=0.0)
        sim.add_line("floor", [(-2.0, 0.0), (2.0, 0.0)])
        sim.add_disks("grains", x=np.column_stack([np.zeros(n), r + 2 * r * np.arange(n)]), r=r)
        weight = float(sim.disks.mass.sum()) * G
        stats = sim.step()
        assert stats.converged
        assert sim.line_resultant("floor").normal == pytest.approx(weight, rel=1e-4)
        counts[method] = stats.sweeps
    assert counts["mprgp"] * 5 < counts["gauss_seidel"], counts


def test_mprgp_needs_the_velocity_measure():
    with pytest.raises(InputError, match="max_velocity_change"):
        SolverSettings(method="mprgp")
    with pytest.raises(InputError, match="solver.method"):
        SolverSettings(method="conjugate")
    assert SolverSpec(method="coloured_gauss_seidel").method == "coloured_gauss_seidel"


def test_serial_sweeps_are_unchanged_by_the_other_methods(bonded_pile):
    """The default stays the serial reference: two runs give the same bits."""
    sim, state, _ = bonded_pile
    settings = replace(velocity_solver("gauss_seidel", 1e-5))
    run_from(sim, state, settings, 3)
    first = sim.contacts.impulse.copy()
    run_from(sim, state, settings, 3)
    assert np.array_equal(first, sim.contacts.impulse)


def _bonded_gaps(sim):
    c = sim.contacts
    bonded = c.bond >= 0
    return c.key[bonded], c.gap[bonded], sim.bonds.length[c.bond[bonded]]


@pytest.mark.parametrize("method", METHODS)
def test_a_converged_step_keeps_bonded_pairs_at_their_distance(bonded_pile, method):
    """The stopping rule bounds what the run depends on: a bonded contact's law is ū_n = 0
    (2.70), so its gap moves only by the velocity error the solver leaves. At 1e-5 m/s over
    100 steps of 1 ms that is ≈ 1e-6 m per contact of a chain; asserted: every bonded pair
    that stays bonded drifts by < 1 % of ε_n ℓ (2e-4 ℓ, the rupture distance in traction)."""
    sim, state, _ = bonded_pile
    run_from(sim, state, velocity_solver(method, 1e-5), 1)
    key0, gap0, length = _bonded_gaps(sim)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = [sim.step() for _ in range(100)]
    assert all(r.converged for r in rows)
    key1, gap1, _ = _bonded_gaps(sim)
    common, a, b = np.intersect1d(key0, key1, return_indices=True)
    assert len(common) > 0.9 * len(key0)  # the bonded packing holds
    drift = np.abs(gap1[b] - gap0[a]) / length[a]
    assert drift.max() < 0.01 * 0.02, f"largest drift {drift.max():.2e} ℓ"


def test_frictional_contacts_skip_the_rolling_law_without_changing_the_solution():
    """Where μ_r = 0 the sweep skips the rolling law (S stays at its bound 0). The solution
    must be that of the full law in the limit μ_r → 0: a pile with μ_r = 1e-30 takes the full
    path everywhere and differs from μ_r = 0 by ~1e-30 relative, far below the 1e-12 here; a
    sweep that dropped a term of the tangential update or of the measure would differ at O(1)."""
    runs = {}
    for mu_r in (0.0, 1e-30):
        sim = settled_pile(300, 0.8, 1.2, seed=5, mu_s=0.4, mu_r=mu_r, wall_mu_s=0.3,
                           solver=SolverSettings(tolerance=1e-6, max_sweeps=500))
        sweeps = [sim.step().sweeps for _ in range(25)]
        runs[mu_r] = (sim.disks.x.copy(), sim.disks.v.copy(), sim.disks.omega.copy(),
                      sim.contacts.impulse.copy(), sweeps)
    x0, v0, w0, imp0, sw0 = runs[0.0]
    x1, v1, w1, imp1, sw1 = runs[1e-30]
    assert sw0 == sw1
    np.testing.assert_allclose(x0, x1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v0, v1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w0, w1, rtol=0, atol=1e-10)
    assert np.all(imp0[:, 2] == 0.0) and np.abs(imp1[:, 2]).max() < 1e-20
    np.testing.assert_allclose(imp0[:, :2], imp1[:, :2], rtol=1e-10, atol=1e-12)
