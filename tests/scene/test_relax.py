"""Relaxation under gravity: the criterion is reached and reported; not reaching it is loud."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from slidesim.scene.build import build_simulation
from slidesim.scene.prepare import deposit_case
from slidesim.analysis.networks import coordination_number
from slidesim.scene.relax import (RelaxationCriterion, RelaxationNotReachedError,
                                  RelaxationWarning, packing_solid_fraction, relax, relax_slope)
from slidesim.state import DISK_DISK

from test_build import tiny_case


@pytest.fixture(scope="module")
def case_and_packing():
    loaded = tiny_case()
    return loaded.case, loaded.section, deposit_case(loaded)


def test_criterion_from_case(case_and_packing):
    case, _, _ = case_and_packing
    c = RelaxationCriterion.from_case(case)
    assert (c.max_velocity, c.kinetic_energy_ratio, c.max_time) == (0.01, 1e-4, 6.0)
    with pytest.raises(ValueError, match="window"):
        RelaxationCriterion(window=0.0)


def test_relax_reaches_the_criterion(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    criterion = RelaxationCriterion.from_case(case)
    seen = []
    report = relax(sim, criterion, progress=seen.append, progress_every=20)
    assert report.reached, report.reason
    assert "max v <" in report.reason
    assert report.max_velocity_m_s < criterion.max_velocity
    assert report.kinetic_energy_ratio < criterion.kinetic_energy_ratio
    assert report.kinetic_energy_j == pytest.approx(sim.kinetic_energy())
    assert report.peak_kinetic_energy_j > 1e3 * report.kinetic_energy_j
    # the criterion held over the window: the last window's steps are all still
    hist = sim.history_arrays()
    window = int(np.ceil(criterion.window / sim.dt))
    assert np.all(hist["max_velocity"][-window:] < criterion.max_velocity)
    assert report.steps == sim.n_steps and report.time_s == pytest.approx(sim.t)
    assert 0 < report.time_s < criterion.max_time
    assert report.wall_time_s > 0 and report.mean_sweeps >= 1
    assert 0.78 < report.solid_fraction < 0.9
    assert 2.5 < report.coordination < 5.0
    assert report.coordination == pytest.approx(coordination_number(sim, compressive=True))
    assert report.max_overlap_m < 0.02 * sim.disks.r.min()
    assert report.n_disks == sim.disks.n and sim.bonds.n == 0
    assert seen and seen[-1]["steps"] == report.steps
    assert report.criterion["max_velocity"] == criterion.max_velocity


def test_not_reached_is_loud(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    short = RelaxationCriterion(max_velocity=0.01, kinetic_energy_ratio=1e-4, max_time=0.1)
    with pytest.warns(RelaxationWarning, match="NOT"):
        report = relax(sim, short)
    assert not report.reached
    assert "max_time 0.1 s reached" in report.reason
    assert report.steps == 25
    assert "NOT RELAXED" in report.summary()
    sim = build_simulation(case, section, packing)
    with pytest.raises(RelaxationNotReachedError, match="max_time_s"):
        relax(sim, short, raise_if_not_reached=True)


def test_relax_slope_bonds_within_domains_only(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    stages = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", RelaxationWarning)
        result = relax_slope(sim, RelaxationCriterion.from_case(case),
                             progress=lambda stage, info: stages.append((stage, info)))
    assert result.reached and result.settle.reached and result.equilibrate.reached
    assert {"relax", "bonds"} <= {s for s, _ in stages}
    assert {"settle", "equilibrate"} == {i["stage"] for s, i in stages if s == "relax"}
    # the floor (σ_a > 0) was sticky while settling, and got its μ_s back
    assert result.settle_line_mu_s == {"floor": 1.0}
    assert sim.table.get("floor", "lower").mu_s == 0.5
    b = sim.bonds
    assert result.bonds_created > 0 and b.n == result.bonds_created - result.bonds_broken
    dd = b.kind == DISK_DISK
    g = sim.disks.group
    assert np.all(g[b.i[dd]] == g[b.j[dd]])           # none between domains (σ_a = 0)
    assert np.count_nonzero(dd) > 0.5 * sim.disks.n
    bodies = sim.segments.body[b.j[~dd]]
    assert np.count_nonzero(~dd) > 0
    assert set(np.asarray(sim.lines.names)[bodies]) == {"floor"}   # walls have σ_a = 0
    # bonded pairs were within δ_cre ℓ when created
    delta = np.where(g[b.i] == 0, 0.03, 0.02)
    delta[~dd] = 0.04
    assert np.all(b.gap0 < delta * b.length)


def test_solid_fraction_of_a_square_lattice():
    # disks of radius 1 on a unit-2 square lattice: ν = π/4 away from the edges
    xs, ys = np.meshgrid(np.arange(40) * 2.0, np.arange(40) * 2.0)
    x = np.column_stack([xs.ravel(), ys.ravel()])
    r = np.ones(len(x))
    nu = packing_solid_fraction(x, r)
    assert nu == pytest.approx(np.pi / 4, rel=0.03)


def test_relaxation_time_step_is_restored(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    result = relax_slope(sim, RelaxationCriterion.from_case(case), dt=2 * sim.dt)
    assert result.reached and sim.dt == case.solver.dt_s
    assert result.settle.steps * 2 * sim.dt == pytest.approx(result.settle.time_s)
    sim.step()   # steps on with the run's Δt
    assert sim.t == pytest.approx(result.settle.time_s + result.equilibrate.time_s + sim.dt)


def test_creep_method_cements_the_lines_at_rest(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    seen = []

    def progress(stage, info):
        seen.append((stage, dict(info), sim.bonds.n, int(np.count_nonzero(sim.bonds.kind
                                                                          != DISK_DISK))))

    with warnings.catch_warnings():
        warnings.simplefilter("error", RelaxationWarning)
        result = relax_slope(sim, RelaxationCriterion.from_case(case), method="creep",
                             pre_settle_s=0.5, ramp_s=0.5, progress=progress)
    assert result.method == "creep" and result.reached and result.pre_settle_s == pytest.approx(
        0.5, abs=sim.dt)
    stages = [i["stage"] for s, i, _, _ in seen if s == "relax"]
    assert stages[0] == "pre_settle" and stages[-1] == "equilibrate"
    assert {"pre_settle", "ramp", "creep", "equilibrate"} == set(stages)
    # no bond while pre-settling; only disk–disk bonds while creeping; line bonds at the end
    assert all(n == 0 for s, i, n, _ in seen if s == "relax" and i["stage"] == "pre_settle")
    assert all(n > 0 and nl == 0 for s, i, n, nl in seen if s == "relax"
               and i["stage"] in ("ramp", "creep"))
    bonds = [i for s, i, _, _ in seen if s == "bonds"]
    assert [b["stage"] for b in bonds] == ["slab", "lines"]
    assert bonds[0]["by_kind"]["line:floor"] == 0 and bonds[1]["by_kind"]["line:floor"] > 0
    # parameters restored: the floor's friction and every σ_a
    assert sim.table.get("floor", "lower").mu_s == 0.5
    assert sim.table.get("floor", "upper").sigma_a == 2.0e4
    assert sim.table.get("lower", "lower").sigma_a == 1.0e4
    assert result.bonds_final_by_kind["line:floor"] == sim.bonds.n - int(
        np.count_nonzero(sim.bonds.kind == DISK_DISK))
    assert set(result.mobilisation) == {"settle", "equilibrate"}
    again = type(result).from_dict(result.as_dict())
    assert again.as_dict() == result.as_dict()
    with pytest.raises(ValueError, match="method"):
        relax_slope(sim, RelaxationCriterion.from_case(case), method="nope")


def test_creep_ramp_that_stalls_cements_the_lines_at_the_hold_friction(case_and_packing):
    """A slab that never slows below the creep speed (creep_speed = 0 here: the ramp can only
    go back up) stalls the ramp after CREEP_RAMP_CAP × ramp_s (f never advanced: no plateau);
    the lines are then held at the hold friction while the slab comes to rest and is cemented,
    and restored afterwards."""
    from slidesim.scene.relax import CREEP_RAMP_CAP, SETTLE_LINE_MU_S

    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    ramps = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", RelaxationWarning)
        result = relax_slope(sim, RelaxationCriterion.from_case(case), method="creep",
                             pre_settle_s=0.3, ramp_s=0.05, creep_speed=0.0,
                             progress=lambda s, i: ramps.append(i) if i.get("stage") == "ramp"
                             else None)
    assert result.reached
    n_full = math.ceil(0.05 / sim.dt - 1e-9)
    assert ramps[-1]["steps"] == CREEP_RAMP_CAP * n_full and ramps[-1]["ke_ratio"] == 0.0
    # held at the ramp's start (f = 0 throughout): the friction the floor used then (|T|/N,
    # ≈ 0 on this flat floor), at least its own 0.5, at most the sticky 1.0
    held = result.cemented_at_mu_s["floor"]
    assert 0.5 <= held <= SETTLE_LINE_MU_S
    assert sim.table.get("floor", "lower").mu_s == 0.5        # restored after cementing
    assert result.bonds_final_by_kind["line:floor"] > 0
    assert type(result).from_dict(result.as_dict()).cemented_at_mu_s == {"floor": held}
    assert "ramp stalled" in result.summary()


def _first_stall(progress, series):
    for step, f in enumerate(series, start=1):
        if progress.stalled(f):
            return step
    return None


def test_ramp_that_dithers_at_a_plateau_is_stalled_after_its_window():
    """f climbs at the full rate to 0.6 and then dithers ±0.004 (full.yaml's ramp at 160 sweeps:
    0.63–0.66): stalled CREEP_STALL_RAMPS × n_full steps after its last advance of
    CREEP_STALL_PROGRESS, which lies within CREEP_STALL_PROGRESS × n_full steps before f first
    reached the plateau."""
    from slidesim.scene.relax import CREEP_STALL_PROGRESS, CREEP_STALL_RAMPS, RampProgress

    n_full = 100
    climb = np.arange(1, 61) / n_full                         # 0.01 … 0.60 at the full rate
    dither = 0.6 + 0.004 * np.sin(np.arange(5000) * 0.3)
    series = np.concatenate([climb, dither])
    assert CREEP_STALL_PROGRESS > 0.004                        # the dither is not progress
    stall = _first_stall(RampProgress(n_full), series)
    window = CREEP_STALL_RAMPS * n_full
    assert 60 - CREEP_STALL_PROGRESS * n_full + window <= stall <= 60 + window


def test_ramp_that_advances_slowly_or_settles_first_is_not_a_plateau():
    """A slow, steady climb (a third of the full rate) reaches 1 without a stall; a slab still
    settling at the start (f = 0 for longer than the plateau window) is not a plateau: only the
    cap of CREEP_RAMP_CAP × n_full stops a ramp that never advances."""
    from slidesim.scene.relax import CREEP_RAMP_CAP, CREEP_STALL_RAMPS, RampProgress

    n_full = 90
    slow = np.minimum(1.0, np.arange(1, 3 * n_full + 1) / (3 * n_full))
    assert _first_stall(RampProgress(n_full), slow) is None
    late = np.concatenate([np.zeros(3 * CREEP_STALL_RAMPS * n_full),
                           np.minimum(1.0, np.arange(1, n_full + 1) / n_full)])
    assert _first_stall(RampProgress(n_full), late) is None
    assert _first_stall(RampProgress(n_full), np.zeros(50 * n_full)) == CREEP_RAMP_CAP * n_full


def test_creep_cements_only_the_listed_lines(case_and_packing):
    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RelaxationWarning)
        result = relax_slope(sim, RelaxationCriterion.from_case(case), method="creep",
                             pre_settle_s=0.3, ramp_s=0.2, cement_lines=[])
    assert result.reached and result.cemented_at_mu_s == {}
    assert result.bonds_final_by_kind["line:floor"] == 0
    assert result.bonds_final_by_kind["disk_disk"] > 0
    assert sim.table.get("floor", "upper").sigma_a == 2.0e4      # the line keeps its σ_a


def test_create_bonds_keeps_the_warm_start(case_and_packing):
    from slidesim.scene.relax import create_bonds_warm

    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    sim.run(steps=60)
    impulses = dict(zip(sim.contacts.key.tolist(), sim.contacts.impulse.tolist()))
    created = create_bonds_warm(sim)
    assert created > 0 and sim.contacts.n == len(impulses)
    c = sim.contacts
    assert dict(zip(c.key.tolist(), c.impulse.tolist())) == impulses
    has = c.bond >= 0
    assert np.count_nonzero(has) > 0
    np.testing.assert_array_equal(sim.bonds.key[c.bond[has]], c.key[has])
    sim.step()   # the next detection attaches the bonds by key in the same way
    c = sim.contacts
    has = c.bond >= 0
    np.testing.assert_array_equal(sim.bonds.key[c.bond[has]], c.key[has])


@pytest.mark.parametrize("measure, expect_pre_settle", [
    ("max_velocity_change", "rms_velocity_change"),   # the collapse under its own rule
    ("mean_impulse_change", "mean_impulse_change"),   # a dimensionless rule keeps its own
])
def test_creep_pre_settle_stopping_rule(case_and_packing, measure, expect_pre_settle):
    """Under a velocity measure the pre-settle (the deposit's collapse) runs under
    PRE_SETTLE_STOPPING and every later stage under the scene's own rule, which is restored."""
    from slidesim.scene.relax.creep import PRE_SETTLE_STOPPING

    case, section, packing = case_and_packing
    sim = build_simulation(case, section, packing)
    own = dataclasses.replace(sim.solver, measure=measure, tolerance=1e-3, relative_tolerance=0.0)
    sim.solver = own
    seen = {}

    def progress(stage, info):
        if stage == "relax":
            seen.setdefault(info["stage"], set()).add((sim.solver.measure, sim.solver.tolerance))

    relax_slope(sim, RelaxationCriterion.from_case(case), method="creep", pre_settle_s=0.2,
                ramp_s=0.2, progress=progress)
    pre_tolerance = (PRE_SETTLE_STOPPING["tolerance"] if expect_pre_settle != measure
                     else own.tolerance)
    assert seen["pre_settle"] == {(expect_pre_settle, pre_tolerance)}
    for stage in ("ramp", "creep", "equilibrate"):
        assert seen[stage] == {(measure, own.tolerance)}, stage
    assert sim.solver == own
