"""The domain-decomposed sweep (slidesim.engine.domain_gs): its slabs, and that it is the serial
sweep in a permuted order."""

from __future__ import annotations

import numpy as np

from slidesim.bench import captured_step
from slidesim.engine import contact_rows, domain_gs, nlgs
from slidesim.packing import settled_pile
from slidesim.simulation import SolverSettings
from slidesim.state import DISK_DISK


def test_slabs_cut_the_longer_side_into_equal_counts():
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.uniform(0.0, 100.0, 1001), rng.uniform(0.0, 10.0, 1001)])
    domain = domain_gs.disk_domains(x, 2)
    assert abs(np.count_nonzero(domain == 0) - np.count_nonzero(domain == 1)) <= 1
    assert x[domain == 0, 0].max() <= x[domain == 1, 0].min()  # cut across x, the longer side
    tall = domain_gs.disk_domains(x[:, ::-1].copy(), 2)
    assert np.array_equal(tall, domain)  # the same cut across y when y is the longer side


def test_a_slab_sweep_is_the_serial_sweep_in_the_slab_order():
    """Slabs share no body, so sweeping them at once is sweeping them one after the other:
    20 slab sweeps give the same bits as 20 serial sweeps over the order slab 0, slab 1,
    interface, forward and backward."""
    sim = settled_pile(400, mu_s=0.4, mu_r=0.1, sigma_a=2e4, wall_mu_s=0.2, dt=1e-3,
                       solver=SolverSettings(tolerance=1e-3, max_sweeps=500), settle_steps=30)
    p, b = captured_step(sim)
    domain = domain_gs.disk_domains(sim.disks.x, domain_gs.DOMAINS)
    order, ptr = domain_gs.domain_contacts(p.i, p.j, p.kind, p.active, b.seg_body,
                                           b.line_inv_mass, domain, domain_gs.DOMAINS)
    assert np.array_equal(np.sort(order), np.flatnonzero(p.active))  # every contact once
    for d in range(domain_gs.DOMAINS):  # a slab's contacts have both bodies in it
        members = order[ptr[d]:ptr[d + 1]]
        dd = p.kind[members] == DISK_DISK
        assert np.all(domain[p.i[members]] == d) and np.all(domain[p.j[members][dd]] == d)
        assert len(members) > 0.3 * len(order)
    assert 0 < ptr[-1] - ptr[-2] < 0.2 * len(order)  # the interface: the contacts across the cut
    measure = nlgs.MEAN_IMPULSE_CHANGE
    for backward in (False, True):
        slab_rows = contact_rows.pack(p, b, DISK_DISK)
        serial_rows = contact_rows.pack(p, b, DISK_DISK)
        partial = np.zeros((domain_gs.DOMAINS, 5))
        for _ in range(20):
            domain_gs.sweep(order, ptr, slab_rows, backward, 1.0, measure, partial)
            nlgs.sweep_range(order, 0, len(order), serial_rows, backward, 1.0, measure)
        assert np.array_equal(slab_rows.contact, serial_rows.contact)
        assert np.array_equal(slab_rows.body, serial_rows.body)
