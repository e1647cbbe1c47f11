"""build_simulation: groups, lines, interactions and disks of a case (SPEC §3, §4)."""

import copy

import numpy as np
import pytest

from slidesim.case import parse_case
from slidesim.scene.build import build_simulation, disk_order, interactions
from slidesim.scene.prepare import deposit_case

TINY = {
    "description": "tiny two-layer box for the preparation tests",
    "section": {
        "domains": [
            {"name": "lower", "material": "rock", "polygon": [[0, 0], [24, 0], [24, 3], [0, 3]]},
            {"name": "upper", "material": "soft", "polygon": [[0, 3], [24, 3], [24, 6], [0, 6]]},
        ],
        "lines": [
            {"name": "floor", "role": "rupture_surface", "points": [[-1, 0], [25, 0]]},
            {"name": "left", "role": "wall", "points": [[0, 9], [0, -1]]},
            {"name": "right", "role": "wall", "points": [[24, -1], [24, 9]]},
        ],
    },
    "materials": {
        "rock": {"density_kg_m3": 2500, "grains": {"d_min_m": 0.6, "d_max_m": 1.2},
                 "mu_s": 0.4, "mu_r": 0.05, "sigma_a_n_m": 1.0e4,
                 "bond": {"delta_cre": 0.03, "eps_n": 0.02, "eps_t": 0.02}},
        "soft": {"grains": {"d_min_m": 0.6, "d_max_m": 1.2}, "mu_s": 0.3, "mu_r": 0.0,
                 "sigma_a_n_m": 5.0e3},
    },
    "lines": {"floor": {"mu_s": 0.5, "mu_r": 0.02, "sigma_a_n_m": 2.0e4,
                        "bond": {"delta_cre": 0.04}},
              "left": {"mu_s": 0.0}, "right": {"mu_s": 0.0}},
    "solver": {"dt_s": 4.0e-3, "convergence": "mean_impulse_change", "tolerance": 1.0e-3,
               "max_sweeps": 100, "min_sweeps": 7},
    "run": {"preparation": {"deposition": {"seed": 3},
                            "relaxation": {"max_velocity_m_s": 0.01,
                                           "kinetic_energy_ratio": 1.0e-4, "max_time_s": 6.0}},
            "duration_s": 1.0},
}


def tiny_case(tmp_path=None, **changes):
    """The tiny case, loaded, with ``changes`` = {"dotted.path": value} applied."""
    data = copy.deepcopy(TINY)
    for dotted, value in changes.items():
        node = data
        *head, last = dotted.split(".")
        for key in head:
            node = node[key]
        node[last] = value
    return parse_case(data, base_dir=tmp_path or ".")


@pytest.fixture(scope="module")
def built():
    loaded = tiny_case()
    packing = deposit_case(loaded)
    return loaded.case, packing, build_simulation(loaded.case, loaded.section, packing)


def test_groups_lines_and_disks(built):
    case, packing, sim = built
    assert sim.table.names == ["lower", "upper", "floor", "left", "right"]
    assert sim.table.kinds == ["domain", "domain", "line", "line", "line"]
    assert sim.lines.names == ["floor", "left", "right"]
    assert sim.segments.n == 3
    assert 150 <= sim.disks.n == packing.n <= 400
    order = disk_order(packing)
    np.testing.assert_array_equal(sim.disks.x, packing.x[order])
    np.testing.assert_array_equal(sim.disks.r, packing.r[order])
    np.testing.assert_array_equal(sim.disks.group, packing.domain[order])
    lower = sim.disks.group == 0
    np.testing.assert_allclose(sim.disks.mass[lower], 2500 * np.pi * sim.disks.r[lower] ** 2)
    np.testing.assert_allclose(sim.disks.mass[~lower], 2600 * np.pi * sim.disks.r[~lower] ** 2)
    assert sim.bonds.n == 0
    assert sim.dt == 4e-3 and sim.theta == 0.5
    assert sim.solver.tolerance == 1e-3 and sim.solver.max_sweeps == 100
    assert sim.solver.min_sweeps == 7
    assert sim.solver.measure == "mean_impulse_change"
    np.testing.assert_allclose(sim.loads[0].g, [0.0, -9.81])


def test_interactions(built):
    case, _, sim = built
    t = sim.table
    own = t.get("lower", "lower")
    assert (own.mu_s, own.mu_r, own.sigma_a, own.delta_cre) == (0.4, 0.05, 1.0e4, 0.03)
    soft = t.get("upper", "upper")
    assert (soft.mu_s, soft.mu_r, soft.sigma_a, soft.delta_cre) == (0.3, 0.0, 5.0e3, 0.02)
    between = t.get("lower", "upper")
    assert between.sigma_a == 0.0                      # SPEC §3: σ_a = 0 between domains
    assert (between.mu_s, between.mu_r) == (0.3, 0.0)  # case default: the smaller ones
    for domain in ("lower", "upper"):
        floor = t.get("floor", domain)
        assert (floor.mu_s, floor.mu_r, floor.sigma_a, floor.delta_cre) == (0.5, 0.02, 2.0e4, 0.04)
        wall = t.get("left", domain)
        assert (wall.mu_s, wall.sigma_a) == (0.0, 0.0)
    # every pair of the case's table is set explicitly, restitution 0 (geomaterials)
    assert set(interactions(case)) == set(case.interaction_table())
    arrays = t.arrays()
    assert np.all(arrays["restitution_n"] == 0)


def test_interaction_override():
    loaded = tiny_case(interactions=[{"between": ["lower", "upper"], "sigma_a_n_m": 2.0e3,
                                      "mu_s": 0.2}])
    sim = build_simulation(loaded.case, loaded.section, deposit_case(loaded))
    between = sim.table.get("upper", "lower")
    assert (between.mu_s, between.sigma_a) == (0.2, 2.0e3)


def test_packing_must_match_the_case(built):
    case, packing, sim = built
    from slidesim.scene.deposition import Packing

    wrong = Packing(packing.x, packing.r, packing.domain, ["upper", "lower"])
    with pytest.raises(ValueError, match="section order"):
        build_simulation(case, tiny_case().section, wrong)
