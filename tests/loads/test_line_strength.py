import math

import numpy as np
import pytest

from slidesim.case import load_case
from slidesim.loads.base import DiskForces
from slidesim.loads.line_strength import LineStrength, weakened_mask
from slidesim.simulation import Simulation, SolverSettings
from slidesim.verification import case_sliding_threshold  # noqa: F401 (suite import works)

G = 9.81


def _bonded_disk(mu_peak=0.5, sigma_a=1e4):
    sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-10, max_sweeps=500))
    sim.add_domain("d", mu_s=0.5, mu_r=1e3)
    sim.add_line("SR", [(-50.0, 0.0), (50.0, 0.0)])
    sim.set_interaction("d", "SR", mu_s=mu_peak, mu_r=1e3, sigma_a=sigma_a)
    sim.add_disks("d", x=[(0.0, 0.5)], r=0.5)
    assert sim.create_bonds() == (1 if sigma_a > 0 else 0)
    sim.mark_reference()
    return sim


def test_residual_friction_after_bond_rupture():
    sim = _bonded_disk()
    strength = LineStrength("SR", residual_mu_s=0.1).attach(sim)
    mass = float(sim.disks.mass[0])
    sim.step()
    assert sim.contacts.mu_s[sim.contacts.bond >= 0] == pytest.approx([0.5])
    pull = 1.5 * 0.5 * (mass * G + 1e4 * 1.0)  # above μ_peak (N + N_a): the bond breaks
    sim.add_load(DiskForces([0], force=(pull, 0.0)))
    sim.run(duration=0.3)
    assert sim.bonds.n == 0
    assert sim.contacts.mu_s[sim.contacts.kind == 1] == pytest.approx([0.1])
    v0, t0 = float(sim.disks.v[0, 0]), sim.t
    sim.run(duration=0.2)
    accel = (float(sim.disks.v[0, 0]) - v0) / (sim.t - t0)
    assert accel == pytest.approx(pull / mass - 0.1 * G, rel=1e-3)
    assert not strength.weakened(sim).any()


def test_slip_weakening_switch_and_mask():
    sim = _bonded_disk(sigma_a=0.0)
    strength = LineStrength("SR", mu_c=0.0, d_c=5.0).attach(sim)
    sim.step()
    assert sim.contacts.mu_s == pytest.approx([0.5])
    sim.disks.x[0, 0] += 5.01  # displacement > D_c
    sim.step()
    assert sim.contacts.mu_s == pytest.approx([0.0])
    assert weakened_mask(sim, [strength]).tolist() == [True]
    assert strength.switch_displacement[0] == pytest.approx(5.01)
    sim.disks.x[0, 0] -= 5.01  # latched
    sim.step()
    assert sim.contacts.mu_s == pytest.approx([0.0])


def test_other_lines_untouched_and_from_case():
    sim = _bonded_disk(sigma_a=0.0)
    sim.add_line("BF", [(-50.0, -1.0), (50.0, -1.0)])
    LineStrength("BF", residual_mu_s=0.01, mu_c=0.0).attach(sim)
    sim.step()
    assert sim.contacts.mu_s == pytest.approx([0.5])
    case = load_case("cases/jiufengershan/quick.yaml").case
    by_name = {s.line: s for s in LineStrength.from_case(case)}
    assert by_name["SR"].mu_c == 0.0 and by_name["SR"].d_c == 5.0
    assert by_name["BF"].residual_mu_s == pytest.approx(0.5008) and by_name["BF"].mu_c is None
    assert "HS" not in by_name


def test_slip_weakening_verification_case():
    from slidesim.verification_loads import case_slip_weakening

    rows = case_slip_weakening()
    assert all(r.passed for r in rows), rows
    assert abs(rows[0].measured - 5.0) < rows[0].tolerance
