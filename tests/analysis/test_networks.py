import numpy as np
import pytest

from slidesim.analysis.fabric import fabric_anisotropy, fabric_tensor
from slidesim.analysis.networks import k_index, load_bearing_skeleton, populations
from slidesim.analysis.pdfs import fit_pdf
from slidesim.analysis.stress import ContactGeometry


def geometry(fn, ft, moment, mu_s=0.5, mu_r=0.1):
    n = len(fn)
    normal = np.tile([0.0, 1.0], (n, 1))
    z = np.zeros(n, np.int32)
    fn = np.asarray(fn, float)
    return ContactGeometry(z, z + 1, np.zeros(n, np.int8), normal, normal[:, ::-1],
                           normal, normal * fn[:, None], fn, np.asarray(ft, float),
                           np.asarray(moment, float), np.full(n, mu_s), np.full(n, mu_r), fn,
                           np.ones(n))


def test_populations_by_threshold():
    g = geometry([1, 1, 1, 1], [0.5, 0.1, 0.5, 0.1], [0.0, 0.1, -0.1, 0.0])
    pops = populations(g)
    assert pops["s-nr"].tolist() == [True, False, False, False]
    assert pops["ns-r"].tolist() == [False, True, False, False]
    assert pops["s-r"].tolist() == [False, False, True, False]
    assert pops["ns-nr"].tolist() == [False, False, False, True]
    assert k_index({"s-nr": 0.1, "ns-r": 0.1}) == 0.0


def test_fabric_isotropic_and_aligned():
    angles = np.linspace(0, np.pi, 360, endpoint=False)
    n = np.column_stack([np.cos(angles), np.sin(angles)])
    assert fabric_tensor(n) == pytest.approx(0.5 * np.eye(2), abs=1e-12)
    assert fabric_anisotropy(n)["a"] == pytest.approx(0.0, abs=1e-12)
    vertical = np.tile([0.0, 1.0], (10, 1))
    out = fabric_anisotropy(vertical, theta_sigma=np.pi / 2)
    assert out["a"] == pytest.approx(2.0) and out["a_signed"] == pytest.approx(2.0)
    assert fabric_anisotropy(vertical, theta_sigma=0.0)["a_signed"] == pytest.approx(-2.0)


def test_exponential_pdf_fit():
    rng = np.random.default_rng(0)
    fit = fit_pdf(rng.exponential(1.0, 200000), bins=40, xi_max=6.0)
    assert fit["beta"] == pytest.approx(1.0, abs=0.1)


class _Disks:
    def __init__(self, n):
        self.n = n


class _Sim:
    def __init__(self, n):
        self.disks = _Disks(n)


def test_skeleton_strips_dead_branches():
    # wall – 0 – 1 – wall is a load path; 2 hangs on 1, 3 hangs on 2 (a dead branch), 4 floats
    i = np.array([0, 0, 1, 2, 3])
    j = np.array([0, 1, 0, 1, 2])
    kind = np.array([1, 0, 1, 0, 0], np.int8)
    n = len(i)
    normal = np.tile([0.0, 1.0], (n, 1))
    fn = np.ones(n)
    g = ContactGeometry(i, j, kind, normal, normal, normal, normal, fn, fn * 0, fn * 0,
                        fn * 0, fn * 0, fn, fn)
    assert load_bearing_skeleton(_Sim(5), g).tolist() == [True, True, False, False, False]


def test_coordination_number_counts_compressive_or_any_force_bearing_contact():
    """Two bonded disks pulled apart hold a tensile contact (N < 0): force-bearing, not
    compressive; a wall contact counts once, and not at all without walls."""
    from slidesim.analysis.networks import coordination_number
    from slidesim.loads.base import DiskForces
    from slidesim.simulation import Simulation

    sim = Simulation(dt=1e-3, gravity=None)
    sim.add_domain("g", sigma_a=1e6)
    sim.add_disks("g", x=[(0.0, 0.0), (1.0, 0.0)], r=0.5)
    sim.create_bonds()
    sim.add_load(DiskForces([1], force=(100.0, 0.0)))
    sim.step()
    assert sim.contacts.impulse[0, 0] < 0
    assert coordination_number(sim) == 1.0 and coordination_number(sim, compressive=True) == 0.0
    floor = Simulation(dt=1e-3)
    floor.add_domain("g")
    floor.add_line("floor", [(-2.0, 0.0), (2.0, 0.0)])
    floor.add_disks("g", x=[(0.0, 0.5)], r=0.5)
    floor.step()
    assert coordination_number(floor, compressive=True) == 1.0
    assert coordination_number(floor, walls=False) == 0.0
