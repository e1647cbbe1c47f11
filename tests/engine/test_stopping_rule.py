"""What a stopping rule leaves behind: the drift of cemented bonds in a packing at rest.

A bonded beam of rigid disks spanning two supports is at rest in the exact solution: a bond
keeps its two material points together (ū_n = 0, 2.70) while its force is below f_a, and
these forces are well below. Every motion is the solver's error, and the bond's separation,
in units of its rupture ellipse (fig. 2.17), is what that error costs: at 1 the bond breaks.
"""

import numpy as np
import pytest

from slidesim.simulation import Simulation, SolverSettings

SPAN = 40  # disks in the bottom row
RADIUS = 0.5  # m
DT = 1e-3  # s
STEPS = 2000  # 2 s


def bonded_beam(**solver) -> Simulation:
    """Two rows of touching disks (40 and 39, r 0.5 m), cemented (σ_a 1e8 N/m, ε 0.02), on
    two short supports under its end disks: a 40 m span carrying its own weight by bending."""
    sim = Simulation(dt=DT, solver=SolverSettings(**solver))
    sim.add_domain("rock", mu_s=0.3, mu_r=0.1, sigma_a=1e8)
    centres = [(2 * RADIUS * k + RADIUS * row, RADIUS + row * np.sqrt(3.0) * RADIUS)
               for row in range(2) for k in range(SPAN - row)]
    end = 2 * RADIUS * (SPAN - 1)
    sim.add_line("left", [(-1.0, 0.0), (1.0, 0.0)])
    sim.add_line("right", [(end - 1.0, 0.0), (end + 1.0, 0.0)])
    sim.add_disks("rock", x=centres, r=RADIUS)
    assert sim.create_bonds() == 155
    return sim


def drift_after_two_seconds(**solver) -> tuple[float, float, float]:
    """(largest bond separation in units of the rupture ellipse, mean sweeps a step, median
    over the steps after the first 0.1 s of the largest force-balance residual of a disk
    against its weight, |m Δv/Δt| / (m g) = |Δv| / (g Δt): at rest every disk's loads
    balance, so what is left is the solver's)."""
    sim = bonded_beam(**solver)
    sweeps = 0
    residuals = []
    for k in range(STEPS):
        v_before = sim.disks.v.copy()
        sweeps += sim.step().sweeps
        if k >= 100:
            residuals.append(np.abs(sim.disks.v - v_before).max() / (9.81 * DT))
    assert sim.bonds.n == 155
    return float(sim.bond_rupture_fractions().max()), sweeps / STEPS, float(np.median(residuals))


def test_a_fresh_bond_sits_at_the_centre_of_its_ellipse():
    sim = bonded_beam()
    np.testing.assert_allclose(sim.bond_rupture_fractions(), 0.0, atol=1e-9)


@pytest.mark.filterwarnings("ignore:Gauss–Seidel did not converge")
def test_velocity_measure_bounds_the_bonds_drift_where_a_relative_change_does_not():
    """The case files' default stopping rule (slidesim.case.settings: the largest velocity
    change 1e-4 m/s, relative 1e-2, ≤ 1 000 sweeps): over 2 s at rest the worst bond moves
    3.6e-4 of its ellipse (measured), so a 100 s run stays under 2 % of the rupture distance;
    bound 1e-3 over 2 s (5 % over 100 s). The quadratic mean at 1e-5 m/s, relative 1e-3 (the
    earlier default) gives 1.6e-4. The relative impulse change at 5e-3 with two sweeps a step
    lets the beam sag: 3.2e-2 of the ellipse in 2 s (measured), a bond broken by the solver
    alone within a minute; bound > 1e-2. Each disk's force balance: in the median step the
    worst disk is out of balance by 3.2e-3 of its weight under the default rule (8e-4 under
    the quadratic mean; bound 5e-3), by 0.55 of it under the loose rule (bound > 0.1)."""
    from slidesim.case.settings import STOPPING_DEFAULTS, SolverSpec

    default = SolverSpec.model_fields["convergence"].default
    for measure in (default, "rms_velocity_change"):
        drift, sweeps, balance = drift_after_two_seconds(measure=measure,
                                                         **STOPPING_DEFAULTS[measure])
        assert drift < 1e-3 and balance < 5e-3, measure
    loose, loose_sweeps, loose_balance = drift_after_two_seconds(
        measure="mean_impulse_change", tolerance=5e-3, min_sweeps=2, max_sweeps=200)
    assert loose > 1e-2 and loose_balance > 0.1
    assert loose_sweeps < sweeps  # the loose rule is cheap: that is its whole appeal


def test_a_relative_tolerance_scales_with_the_fastest_disk_and_never_undercuts_the_absolute():
    from slidesim.step import step_tolerance

    settings = SolverSettings(measure="rms_velocity_change", tolerance=1e-4,
                              relative_tolerance=1e-3)
    at_rest = np.zeros((3, 2))
    flowing = np.array([[0.0, 0.0], [3.0, 4.0], [-1.0, 0.0]])  # fastest: 5 m/s
    assert step_tolerance(settings, at_rest) == 1e-4
    assert step_tolerance(settings, flowing) == pytest.approx(5e-3)
    plain = SolverSettings(measure="rms_velocity_change", tolerance=1e-4)
    assert step_tolerance(plain, flowing) == 1e-4


def test_a_relative_tolerance_needs_a_measure_in_metres_per_second():
    from slidesim.errors import InputError

    with pytest.raises(InputError, match="relative_tolerance applies to a measure in m/s"):
        SolverSettings(measure="mean_impulse_change", relative_tolerance=1e-3)
    with pytest.raises(InputError, match="relative_tolerance"):
        SolverSettings(measure="rms_velocity_change", relative_tolerance=1.5)


def test_the_case_files_know_the_solvers_measures():
    """slidesim.case.settings keeps its own copy of the velocity measures (it must load without
    numba): it must name the same measures as the solver."""
    from slidesim.case.settings import STOPPING_DEFAULTS, VELOCITY_MEASURES
    from slidesim.engine.nlgs import MEASURES
    from slidesim import solver_settings

    assert set(STOPPING_DEFAULTS) == set(MEASURES)
    assert set(VELOCITY_MEASURES) == set(solver_settings.VELOCITY_MEASURES)


def test_a_stalled_step_stops_at_a_window_without_progress_and_counts_as_not_converged():
    """The beam's first step at a tolerance Gauss–Seidel cannot reach (1e-12 m/s): the chain of
    40 disks corrects by about one contact a sweep, so the largest correction falls slowly.
    With stall_sweeps 50 the sweeps stop at the first 50-sweep window that cut the measure by
    less than 10 %, a multiple of 50 and well before the cap, and the step is not converged.
    Steps that converge before a window ends are not touched: at 1e-2 m/s (2–6 sweeps a step)
    the rule changes no bit."""
    tight = dict(tolerance=1e-12, max_sweeps=5000, measure="max_velocity_change")
    capped = bonded_beam(**tight).step()
    stalled_sim = bonded_beam(**tight, stall_sweeps=50)
    stalled = stalled_sim.step()
    assert not capped.converged and capped.sweeps == 5000
    assert not stalled.converged and stalled.sweeps % 50 == 0 and stalled.sweeps < 5000
    assert stalled_sim.nonconverged_steps == 1
    easy = dict(tolerance=1e-2, max_sweeps=5000, measure="max_velocity_change")
    plain, ruled = bonded_beam(**easy), bonded_beam(**easy, stall_sweeps=50)
    for _ in range(20):
        a, b = plain.step(), ruled.step()
        assert a.converged and b.converged and a.sweeps == b.sweeps
    assert np.array_equal(plain.disks.v, ruled.disks.v)


def test_stall_sweeps_is_checked_where_it_enters():
    from slidesim.errors import InputError

    with pytest.raises(InputError, match="stall_sweeps"):
        SolverSettings(stall_sweeps=-1)
