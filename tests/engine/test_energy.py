"""The step's energy ledger (slidesim.step.energy): KE⁺ − KE⁻ = W_loads + W_contacts exactly,
gravity's work is m g · Δx, and frictional sliding dissipates μ N per metre slid."""

import math

import numpy as np
import pytest

from slidesim.packing import settled_pile
from slidesim.verification import incline_scene


def _ledger(sim, steps):
    ke = [sim.disks.kinetic_energy()]
    loads, contacts = [], []
    for _ in range(steps):
        stats = sim.step()
        ke.append(stats.kinetic_energy)
        loads.append(stats.load_work)
        contacts.append(stats.contact_work)
    return np.array(ke), np.array(loads), np.array(contacts)


def test_sliding_block_dissipates_mu_n_per_metre():
    """A disk sliding (rolling blocked by μ_r) down a 30° incline with μ_s = 0.2: over each step
    the contacts dissipate μ_s m g cos θ × the distance slid, to the solver's tolerance."""
    sim, down, _ = incline_scene(30.0, mu_s=0.2, mu_r=10.0)
    x0 = sim.disks.x[0].copy()
    ke, loads, contacts = _ledger(sim, 1000)
    # the identity holds to rounding at every step
    np.testing.assert_allclose(np.diff(ke), loads + contacts, rtol=0, atol=1e-9 * ke.max())
    m, g, a = sim.disks.mass[0], 9.81, math.radians(30.0)
    slid = float((sim.disks.x[0] - x0) @ down)
    assert slid > 1.0
    np.testing.assert_allclose(loads.sum(), m * g * math.sin(a) * slid, rtol=1e-9)
    np.testing.assert_allclose(-contacts.sum(), 0.2 * m * g * math.cos(a) * slid, rtol=1e-6)


def test_column_collapse_dissipates_and_creates_little():
    """A granular column collapsing once its right wall is taken away: gravity's work is
    m g · Δy of the disks (θ = 1/2), the contacts dissipate part of it, and the energy the
    solver creates (steps with W_contacts > 0: overlap correction, unconverged sweeps) stays
    below 1 % of what gravity released."""
    sim = settled_pile(300, seed=3, width=8.0, settle_steps=200)
    right = sim.segments.body == sim.lines.names.index("right")
    sim.segments.a[right, 0] += 100.0
    sim.segments.b[right, 0] += 100.0
    y0 = sim.disks.x[:, 1].copy()
    ke, loads, contacts = _ledger(sim, 800)
    np.testing.assert_allclose(np.diff(ke), loads + contacts, rtol=0, atol=1e-9 * ke.max())
    released = float(np.sum(sim.disks.mass * 9.81 * (y0 - sim.disks.x[:, 1])))
    np.testing.assert_allclose(loads.sum(), released, rtol=1e-9)
    assert released > 100 * sim.disks.mass.sum() * 9.81 * 1e-3   # the column falls (> 0.1 m)
    dissipated = -contacts.sum()
    assert 0.1 * released < dissipated < released          # still flowing: the rest is KE
    assert contacts[contacts > 0].sum() < 0.01 * released
