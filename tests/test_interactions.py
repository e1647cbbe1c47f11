"""The interaction table: one symmetric mixing rule for two domains, a line's own law."""

from __future__ import annotations

import numpy as np
import pytest

from slidesim.interactions import PARAMETERS, Interaction, InteractionTable, mix_domains
from slidesim.simulation import Simulation


def _pair_mu(first: str, second: str) -> float:
    """μ_s of the contact of two touching disks, the disk of ``first`` added first."""
    sim = Simulation(dt=1e-3, gravity=None)
    sim.add_domain("sand", mu_s=0.6, mu_r=0.1)
    sim.add_domain("clay", mu_s=0.2, mu_r=0.3)
    sim.add_disks(first, x=[(0.0, 0.0)], r=0.5)
    sim.add_disks(second, x=[(1.0, 0.0)], r=0.5)
    sim.step()
    (mu,) = sim.contacts.mu_s
    return float(mu)


def test_two_domains_mix_symmetrically_whichever_disk_comes_first():
    assert _pair_mu("sand", "clay") == _pair_mu("clay", "sand") == 0.2


def test_the_table_is_symmetric_and_uses_the_smaller_value():
    table = InteractionTable()
    for name in ("sand", "clay"):
        table.add_group(name, "domain")
    table.set("sand", "sand", Interaction(mu_s=0.6, mu_r=0.1, sigma_a=1e4))
    table.set("clay", "clay", Interaction(mu_s=0.2, mu_r=0.3))
    for name, array in table.arrays().items():
        np.testing.assert_array_equal(array, array.T, err_msg=name)
    mixed = table.get("clay", "sand")
    assert (mixed.mu_s, mixed.mu_r, mixed.sigma_a) == (0.2, 0.1, 0.0)
    assert table.get("sand", "clay") == mixed == mix_domains(table.get("sand", "sand"),
                                                             table.get("clay", "clay"))


def test_mix_domains_is_symmetric_in_every_parameter():
    a = Interaction(mu_s=0.6, mu_r=0.0, delta_cre=0.05, eps_n=0.01, restitution_n=0.5)
    b = Interaction(mu_s=0.1, mu_r=0.2, delta_cre=0.01, eps_n=0.03, restitution_n=0.2)
    assert mix_domains(a, b) == mix_domains(b, a)
    for name in PARAMETERS:
        expected = 0.0 if name == "sigma_a" else min(getattr(a, name), getattr(b, name))
        assert getattr(mix_domains(a, b), name) == expected


def test_case_files_use_the_same_rule():
    from slidesim.case import load_case

    case = load_case("cases/jiufengershan/quick.yaml").case
    table = case.interaction_table()
    domains = list(case.domain_materials)
    for i, a in enumerate(domains):
        for b in domains[i + 1:]:
            ma, mb = (case.materials[case.domain_materials[d]] for d in (a, b))
            mixed = mix_domains(Interaction(mu_s=ma.mu_s, mu_r=ma.mu_r),
                                Interaction(mu_s=mb.mu_s, mu_r=mb.mu_r))
            assert table[(a, b)]["mu_s"] == mixed.mu_s and table[(a, b)]["sigma_a_n_m"] == 0.0


def _disk_on_line(**line_law) -> Simulation:
    sim = Simulation(dt=1e-3)
    sim.add_line("floor", [(-5.0, 0.0), (5.0, 0.0)], **line_law)
    sim.add_domain("sand", mu_s=0.7)  # added after the line: the line's law still applies
    sim.add_disks("sand", x=[(0.0, 0.5)], r=0.5)
    sim.step()
    return sim


def test_add_line_keywords_set_the_law_of_the_line_with_every_domain():
    sim = _disk_on_line(mu_s=0.3, mu_r=0.05)
    (mu_s,), (mu_r,) = sim.contacts.mu_s, sim.contacts.mu_r
    assert (mu_s, mu_r) == (0.3, 0.05)
    sim.set_interaction("sand", "floor", mu_s=0.1)  # an explicit pair still wins
    sim.step()
    assert tuple(sim.contacts.mu_s) == (0.1,)
    assert tuple(_disk_on_line().contacts.mu_s) == (Interaction().mu_s,)


def test_remove_group_renumbers_the_explicit_entries():
    table = InteractionTable()
    for name, kind in (("a", "domain"), ("wall", "line"), ("b", "domain")):
        table.add_group(name, kind)
    table.set("b", "b", Interaction(mu_s=0.1))
    table.set("a", "wall", Interaction(mu_s=0.9))
    assert table.remove_group("wall") == 1
    assert table.names == ["a", "b"] and table.get("b", "b").mu_s == 0.1
    assert table.arrays()["mu_s"].shape == (2, 2)
    with pytest.raises(KeyError):
        table.index("wall")
