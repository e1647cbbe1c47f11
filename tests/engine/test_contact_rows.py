"""The sweep kernel on hand-made local problems (slidesim.engine.nlgs.sweep_range through
slidesim.engine.gauss_seidel.solve) and the rows it works on (slidesim.engine.contact_rows)."""

import numpy as np
import pytest

from slidesim.engine import contact_rows, gauss_seidel, nlgs
from slidesim.state import DISK_DISK, DISK_LINE

G, DT = 9.81, 1e-3


def _problems(kinds, normals, mu_s=0.5, mu_r=0.0, u_min=0.0, ut_target=0.0):
    c = len(kinds)
    inv_mass = np.array([1.0 / 10.0, 1.0 / 20.0])
    inv_inertia = np.array([1.0 / 5.0, 1.0 / 8.0])
    r = np.array([1.0, 1.5])
    i = np.zeros(c, np.int32)
    j = np.array([1 if k == DISK_DISK else 0 for k in kinds], np.int32)
    inv_mn = np.array([inv_mass[0] + (inv_mass[1] if k == DISK_DISK else 0.0) for k in kinds])
    inv_mt = np.array([inv_mass[0] + r[0] ** 2 * inv_inertia[0]
                       + ((inv_mass[1] + r[1] ** 2 * inv_inertia[1]) if k == DISK_DISK else 0.0)
                       for k in kinds])
    p = nlgs.LocalProblems(
        i=i, j=j, kind=np.array(kinds, np.int8), normal=np.array(normals, float),
        impulse=np.zeros((c, 3)), mu_s=np.full(c, mu_s), mu_r=np.full(c, mu_r),
        roll_length=np.full(c, 1.0), tensile=np.zeros(c), u_min=np.full(c, u_min),
        ut_target=np.full(c, ut_target), w_target=np.zeros(c), active=np.ones(c, np.bool_),
        inv_mn=inv_mn, inv_mt=inv_mt, inv_mr=np.full(c, inv_inertia.sum()))
    b = nlgs.Bodies(v=np.zeros((2, 2)), omega=np.zeros(2), inv_mass=inv_mass,
                    inv_inertia=inv_inertia, r=r, line_v=np.zeros((1, 2)),
                    line_inv_mass=np.zeros((1, 2)), seg_body=np.zeros(1, np.int32))
    return p, b


PARAMS = nlgs.SolverParams(1e-12, 100, 1, nlgs.MAX_VELOCITY_CHANGE, False, 1.0)
NO_DOMAINS = np.zeros(0, np.int64)


def test_pack_then_unpack_gives_back_the_same_arrays():
    p, b = _problems([DISK_DISK, DISK_LINE], [[0.0, 1.0], [0.6, 0.8]])
    p.impulse[:] = [[1.0, 0.5, 0.1], [2.0, -0.25, 0.0]]
    b.v[:] = [[1.0, -2.0], [0.5, 0.25]]
    b.omega[:] = [0.3, -0.7]
    rows = contact_rows.pack(p, b, DISK_DISK)
    assert rows.contact.shape == (2, contact_rows.CONTACT_WIDTH)
    assert rows.body.shape == (2, contact_rows.BODY_WIDTH)
    np.testing.assert_array_equal(rows.contact[:, contact_rows.IMP_N], [1.0, 2.0])
    np.testing.assert_array_equal(rows.body[:, contact_rows.RADIUS], b.r)
    assert rows.line_v is b.line_v  # the line bodies are updated in place, not copied
    saved = (p.impulse.copy(), b.v.copy(), b.omega.copy())
    p.impulse[:] = 0.0
    b.v[:] = 0.0
    b.omega[:] = 0.0
    contact_rows.unpack(rows, p, b)
    for before, after in zip(saved, (p.impulse, b.v, b.omega)):
        np.testing.assert_array_equal(before, after)


def test_disk_on_a_fixed_floor_gets_its_weight_in_one_sweep():
    """Signorini (2.40): a disk falling at g Δt onto a fixed line stops; N = m g Δt."""
    p, b = _problems([DISK_LINE], [[0.0, 1.0]])
    b.v[0] = [0.0, -G * DT]
    sweeps, measure, converged = gauss_seidel.solve(p, b, PARAMS, gauss_seidel.SERIAL, NO_DOMAINS)
    assert converged and sweeps <= 2
    assert p.impulse[0, 0] == pytest.approx(10.0 * G * DT, rel=1e-12)
    assert abs(b.v[0, 1]) < 1e-15


def test_sliding_contact_is_held_at_the_coulomb_bound():
    """Coulomb (2.41–2.42): a disk sliding fast along a floor keeps |T| = μ_s N, T opposing
    the slip, and slows by μ_s N / m."""
    p, b = _problems([DISK_LINE], [[0.0, 1.0]], mu_s=0.3)
    b.v[0] = [5.0, -G * DT]  # t = (n_y, −n_x) = (1, 0): u_t = +5 m/s
    gauss_seidel.solve(p, b, PARAMS, gauss_seidel.SERIAL, NO_DOMAINS)
    n, t = p.impulse[0, 0], p.impulse[0, 1]
    assert n == pytest.approx(10.0 * G * DT)
    assert t == pytest.approx(-0.3 * n)
    assert b.v[0, 0] == pytest.approx(5.0 - 0.3 * n / 10.0)


def test_two_disks_pressed_together_separate_at_zero_normal_velocity():
    """Two approaching disks: the normal impulse makes their normal relative velocity zero and
    conserves momentum (the impulse acts on both, opposite)."""
    p, b = _problems([DISK_DISK], [[1.0, 0.0]], mu_s=0.0)
    b.v[:] = [[-1.0, 0.0], [1.0, 0.0]]  # disk 0 at the right of disk 1 (n from 1 to 0): closing
    momentum = (b.v / b.inv_mass[:, None]).sum(axis=0)
    gauss_seidel.solve(p, b, PARAMS, gauss_seidel.SERIAL, NO_DOMAINS)
    assert b.v[0, 0] - b.v[1, 0] == pytest.approx(0.0, abs=1e-14)
    np.testing.assert_allclose((b.v / b.inv_mass[:, None]).sum(axis=0), momentum, atol=1e-12)
    assert p.impulse[0, 0] > 0.0


def test_serial_and_coloured_orders_agree_on_a_small_problem():
    """The serial order is the degenerate colouring: on independent contacts both orders give
    the same bits."""
    p1, b1 = _problems([DISK_LINE, DISK_DISK], [[0.0, 1.0], [0.6, 0.8]])
    b1.v[:] = [[0.2, -0.5], [0.0, 0.3]]
    p2, b2 = _problems([DISK_LINE, DISK_DISK], [[0.0, 1.0], [0.6, 0.8]])
    b2.v[:] = b1.v
    s1 = gauss_seidel.solve(p1, b1, PARAMS, gauss_seidel.SERIAL, NO_DOMAINS)
    s2 = gauss_seidel.solve(p2, b2, PARAMS, gauss_seidel.COLOURED, NO_DOMAINS)
    assert s1[2] and s2[2]
    np.testing.assert_allclose(p1.impulse, p2.impulse, rtol=1e-10, atol=1e-14)


def test_velocity_measures_of_a_sweep_are_its_largest_and_quadratic_mean_correction():
    """One sweep from rest of two contacts: the first (disk–line) stops a disk falling at g Δt,
    |Δu| = g Δt; the second (disk–disk, separating) does nothing. The largest correction is
    g Δt, the quadratic mean g Δt / √2."""
    p, b = _problems([DISK_LINE, DISK_DISK], [[0.0, 1.0], [1.0, 0.0]], mu_s=0.0)
    b.v[0] = [0.0, -G * DT]
    p.u_min[1] = -1.0  # the pair may approach at 1 m/s: its law is met with N = 0
    order = np.arange(2)

    def measured(measure):
        rows = contact_rows.pack(p, b, DISK_DISK)
        sums = nlgs.sweep_range(order, 0, 2, rows, False, 1.0, measure)
        return nlgs.sweep_measure(measure, *sums, 2, 0.0)[0], rows.contact.copy()

    largest, rows_max = measured(nlgs.MAX_VELOCITY_CHANGE)
    mean, rows_rms = measured(nlgs.RMS_VELOCITY_CHANGE)
    assert largest == pytest.approx(G * DT, rel=1e-12)
    assert mean == pytest.approx(G * DT / np.sqrt(2.0), rel=1e-12)
    # the largest correction alone skips the other sums, not the solution
    np.testing.assert_array_equal(rows_max, rows_rms)


@pytest.mark.parametrize("measure", [nlgs.MAX_VELOCITY_CHANGE, nlgs.RMS_VELOCITY_CHANGE])
def test_velocity_measures_stop_the_same_solve_at_the_same_solution(measure):
    """Both velocity measures stop a stack (disk 1 resting on disk 0 on a floor) at its exact
    solution: both at rest, the floor carrying both weights."""
    p, b = _problems([DISK_LINE, DISK_DISK], [[0.0, 1.0], [0.0, -1.0]])
    b.v[:] = [[0.0, -G * DT], [0.0, -G * DT]]
    sweeps, measure_value, converged = gauss_seidel.solve(
        p, b, nlgs.SolverParams(1e-12, 1000, 1, measure, False, 1.0), gauss_seidel.SERIAL,
        NO_DOMAINS)
    assert converged and measure_value < 1e-12
    np.testing.assert_allclose(b.v, 0.0, atol=1e-12)
    assert p.impulse[0, 0] == pytest.approx(30.0 * G * DT, rel=1e-9)  # both disks' weight
