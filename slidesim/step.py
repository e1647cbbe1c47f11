"""One NSCD time step as a readable list of named phases (SPEC §2).

    choose_dt → drive_lines → detect_contacts → free_velocity → solve_contacts → energy
    → integrate → break_bonds → record

Each phase is a small function of the :class:`~slidesim.simulation.Simulation` that takes what
it needs and returns what the next phases need (the restitution of the contacts, the loads'
forces): nothing passes through hidden attributes. The numba kernels they call live in
:mod:`slidesim.engine`. To change the order or add a phase, edit :func:`step`; benchmarks time
the same list (``step(sim, timers)``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from slidesim.engine import bonds as bond_kernels
from slidesim.engine import integrate as integrate_kernels
from slidesim import time_step
from slidesim.engine import anderson, contact_list, domain_gs, gauss_seidel, mprgp, nlgs
from slidesim.errors import SolverDivergedError, SolverNotConvergedError
from slidesim.state import DISK_DISK, DISK_LINE, Contacts

STATE_FIELDS = {
    "disks": ("x", "theta", "v", "omega", "r", "mass", "inertia", "group", "x_ref"),
    "lines": ("v", "inv_mass", "force", "displacement"),
    "segments": ("a", "b"),
    "bonds": ("i", "j", "kind", "key", "anchor_i", "anchor_j", "length", "strength", "eps_n",
              "eps_t", "gap0"),
    "contacts": ("i", "j", "kind", "key", "normal", "gap", "shift", "impulse", "mu_s", "mu_r",
                 "bond"),
}



@dataclass
class StepStats:
    """Statistics of one step.

    sweeps: Gauss–Seidel sweeps; residual: final convergence measure; converged: bool;
    max_overlap: m, largest overlap at the end of the step; n_contacts: pairs in the contact
    list; n_active: contacts carrying a nonzero normal impulse; n_bonds: intact bonds;
    n_broken: bonds broken during the step; kinetic_energy: J; max_velocity: m/s;
    load_work: J, work of every load on the disks over the step; contact_work: J, work of the
    contact impulses on the disks (≤ 0: dissipated; > 0: created, see
    :func:`slidesim.step.energy`); KE⁺ − KE⁻ = load_work + contact_work.
    """

    t: float
    sweeps: int
    residual: float
    converged: bool
    max_overlap: float
    n_contacts: int
    n_active: int
    n_bonds: int
    n_broken: int
    kinetic_energy: float
    max_velocity: float
    load_work: float = 0.0
    contact_work: float = 0.0


def step(sim, timers: dict[str, float] | None = None):
    """Advance ``sim`` by one step of Δt and return its :class:`StepStats`.

    ``timers``: when given, the seconds of each phase are added to ``timers[phase name]``
    (:func:`slidesim.bench.timed_step`)."""
    run = _timed(timers)
    run(choose_dt, sim)
    line_v_minus = run(drive_lines, sim)
    restitution = run(detect_contacts, sim)
    v_free, omega_free, line_v_free, load_parts = run(free_velocity, sim)
    free = (v_free.copy(), omega_free.copy())      # the solver updates v_free in place
    v_plus, omega_plus, line_v_plus, sweeps, residual, converged = run(
        solve_contacts, sim, v_free, omega_free, line_v_free, line_v_minus, restitution)
    work = run(energy, sim, load_parts, *free, v_plus, omega_plus)
    run(integrate, sim, v_plus, omega_plus, line_v_minus, line_v_plus)
    n_broken = run(break_bonds, sim)
    return run(record, sim, sweeps, residual, converged, n_broken, work)


def _timed(timers: dict[str, float] | None):
    """``run(phase, *args)``: calls the phase; with ``timers``, adds its seconds under its name."""
    if timers is None:
        return lambda phase, *args: phase(*args)
    clock = time.perf_counter

    def run(phase, *args):
        start = clock()
        out = phase(*args)
        timers[phase.__name__] = timers.get(phase.__name__, 0.0) + clock() - start
        return out

    return run


# ---------------------------------------------------------------------------------- phases
def choose_dt(sim) -> None:
    """The adaptive Δt of :mod:`slidesim.time_step`, when the simulation has one."""
    time_step.apply(sim)


def drive_lines(sim) -> np.ndarray:
    """Set the imposed velocities (at t + Δt) and applied forces of the line bodies.

    Returns the line velocities at the start of the step, (nb, 2) m/s.
    """
    lines = sim.lines
    v_minus = lines.v.copy()
    t_end = sim.t + sim.dt
    for body, driver in enumerate(sim.drivers):
        if driver.velocity is not None:
            start, end = driver.velocity(sim.t), driver.velocity(t_end)
            for axis in range(2):
                if not driver.free_axes[axis]:  # imposed: v⁻ = v(t), v⁺ = v(t + Δt)
                    v_minus[body, axis] = start[axis]
                    lines.v[body, axis] = end[axis]
        lines.force[body] = driver.force(t_end) if driver.force is not None else 0.0
    return v_minus


def pair_keys(n_disks: int, n_segments: int, i, j, kind) -> np.ndarray:
    """Persistent int64 key of each pair: i·(n + ns) + (j, or n + j for a segment)."""
    width = np.int64(n_disks + n_segments)
    second = np.where(kind == DISK_DISK, j, n_disks + j).astype(np.int64)
    return i.astype(np.int64) * width + second


def alert_distance(sim) -> float:
    """Effective alert distance, m (see :class:`Simulation`)."""
    base = sim.alert_distance if sim.alert_distance is not None else 0.1 * float(sim.disks.r.min())
    speed = float(np.sqrt(np.max(np.einsum("ij,ij->i", sim.disks.v, sim.disks.v)))) if sim.disks.n else 0.0
    if sim.lines.n:
        speed += float(np.max(np.abs(sim.lines.v)))
    return max(base, 2.5 * sim.dt * speed, 1.05 * sim.bonds.reach())


def second_group(sim, j, kind) -> np.ndarray:
    """Interaction group of the second body of each pair: a disk's domain or a line's group."""
    out = np.empty(len(j), np.int32)
    pair = kind == DISK_DISK
    out[pair] = sim.disks.group[j[pair]]
    out[~pair] = sim.lines.group[sim.segments.body[j[~pair]]]
    return out


def detect_contacts(sim) -> np.ndarray:
    """Candidate pairs → the contact list (sorted by pair key), with bonds and warm-start
    impulses attached (:mod:`slidesim.engine.contact_list`).

    Returns the restitution coefficients of the contacts, (c, 3) (ρ_n, ρ_t, ρ_w)."""
    disks, segs = sim.disks, sim.segments
    cand = sim.detector.detect(disks.x, disks.r, segs.a, segs.b, alert_distance(sim),
                               sim.periodic_x)  # sorted by pair key, views of its buffers
    key = pair_keys(disks.n, segs.n, cand.i, cand.j, cand.kind)
    impulse = contact_list.warm_start(key, sim.contacts.key, sim.contacts.impulse)  # SPEC §2
    # bonds: every intact bond must be among the candidates (the alert distance covers their
    # reach); one that is not has separated past its ellipse and is broken here
    bond = np.full(len(key), -1, np.int32)
    if sim.bonds.n:
        where = contact_list.positions(key, sim.bonds.key)
        found = where >= 0
        if not found.all():
            sim.bonds.keep(found)
            where = where[found]
        bond[where] = np.arange(sim.bonds.n, dtype=np.int32)
    table = sim.table.arrays()
    mu_s, mu_r, restitution = contact_list.pair_parameters(
        cand.i, cand.j, cand.kind, disks.group, sim.lines.group[segs.body], table["mu_s"],
        table["mu_r"], table["restitution_n"], table["restitution_t"], table["restitution_w"])
    sim.contacts = Contacts(
        i=cand.i.copy(), j=cand.j.copy(), kind=cand.kind.copy(), key=key,
        normal=cand.normal.copy(), gap=cand.gap.copy(), shift=cand.shift.copy(),
        impulse=impulse, mu_s=mu_s, mu_r=mu_r, bond=bond)
    for modify in sim.contact_modifiers:  # e.g. slip weakening changes mu_s per contact
        modify(sim, sim.contacts)
    return restitution


def free_velocity(sim):
    """v_free = v⁻ + Δt M⁻¹ F_ext (SPEC §2 step 2), for disks and force-driven line axes.

    Returns v_free (n, 2), ω_free (n,), the line velocities (nb, 2) and the loads' parts
    [(name, force (n, 2) N, torque (n,) N·m)] for :func:`energy`."""
    disks = sim.disks
    force = np.zeros((disks.n, 2))
    torque = np.zeros(disks.n)
    parts = []
    for load in sim.loads:
        f, tq = np.zeros((disks.n, 2)), np.zeros(disks.n)
        load.apply(sim, sim.t, f, tq)
        force += f
        torque += tq
        parts.append((load_name(load), f, tq))
    v_free = disks.v + sim.dt * force / disks.mass[:, None]
    omega_free = disks.omega + sim.dt * torque / disks.inertia
    line_v_free = sim.lines.v + sim.dt * sim.lines.force * sim.lines.inv_mass
    return v_free, omega_free, line_v_free, parts


def step_tolerance(settings, v_minus) -> float:
    """The step's tolerance: ``settings.tolerance``, or for a velocity measure with a
    ``relative_tolerance`` ρ, max(tolerance, ρ V) with V the largest disk speed at the start of
    the step (m/s): an absolute bound at rest (what bonds drift by), a relative one in a flow
    (where a correction of 1e-4 m/s on 10 m/s changes nothing a user reads)."""
    if settings.relative_tolerance == 0.0 or v_minus.shape[0] == 0:
        return settings.tolerance
    speed = float(np.sqrt((v_minus[:, 0] ** 2 + v_minus[:, 1] ** 2).max()))
    return max(settings.tolerance, settings.relative_tolerance * speed)


GROUPINGS = {"gauss_seidel": gauss_seidel.SERIAL, "coloured_gauss_seidel": gauss_seidel.COLOURED,
             "domain_gauss_seidel": gauss_seidel.SLABS}
"""The sweeps' order of each Gauss–Seidel method."""
NO_DOMAINS = np.zeros(0, np.int64)


def solve_contacts(sim, v_free, omega_free, line_v_free, line_v_minus, restitution):
    """Nonlinear Gauss–Seidel on the contact impulses (``restitution``: (c, 3) from
    :func:`detect_contacts`); returns v⁺, ω⁺, line v⁺ and stats."""
    disks, c = sim.disks, sim.contacts
    bodies = nlgs.Bodies(v_free, omega_free, 1.0 / disks.mass, 1.0 / disks.inertia, disks.r,
                         line_v_free, sim.lines.inv_mass, sim.segments.body)
    nc = c.n
    bonded = c.bond >= 0
    tensile = np.zeros(nc)
    tensile[bonded] = sim.bonds.strength[c.bond[bonded]] * sim.dt
    roll_length = np.where(c.kind == DISK_DISK, disks.r[c.i] + disks.r[np.where(c.kind == DISK_DISK, c.j, 0)],
                           disks.r[c.i]) if nc else np.zeros(0)
    problems = nlgs.LocalProblems(
        c.i, c.j, c.kind, c.normal, c.impulse, c.mu_s, c.mu_r, roll_length, tensile,
        np.empty(nc), np.empty(nc), np.empty(nc), np.empty(nc, np.bool_), np.empty(nc),
        np.empty(nc), np.empty(nc))
    start = nlgs.StepStart(disks.v, disks.omega, line_v_minus, c.gap, bonded, restitution)
    nlgs.prepare_local_problems(problems, bodies, start, sim.dt, sim.theta)
    settings = sim.solver
    tolerance = step_tolerance(settings, disks.v)
    if settings.method == "mprgp":  # warm start inside: the free velocities stay free here
        sweeps, residual, converged = mprgp.solve(problems, bodies, tolerance,
                                                  settings.max_sweeps)
    else:
        nlgs.warm_start(problems, bodies)
        params = nlgs.SolverParams(tolerance, settings.max_sweeps, settings.min_sweeps,
                                   nlgs.MEASURES[settings.measure], settings.symmetric,
                                   settings.relaxation, settings.stall_sweeps)
        grouping = GROUPINGS[settings.method]
        domain = (domain_gs.disk_domains(disks.x, domain_gs.DOMAINS)
                  if grouping == gauss_seidel.SLABS else NO_DOMAINS)
        solve = anderson.solve if settings.acceleration == "anderson" else gauss_seidel.solve
        sweeps, residual, converged = solve(problems, bodies, params, grouping, domain)
    sim.contact_updates += sweeps * int(problems.active.sum())
    if not converged and settings.on_nonconvergence == "raise":
        raise SolverNotConvergedError(
            f"the contact solver ({settings.method}) did not converge at t = {sim.t:.6g} s: "
            f"residual {residual:.3g} after {sweeps} sweeps (tolerance {tolerance:.3g}); raise solver.max_sweeps, "
            "loosen solver.tolerance or reduce dt")
    return bodies.v, bodies.omega, bodies.line_v, sweeps, residual, converged


def load_name(load) -> str:
    """A load's name in the energy ledger: its ``name`` attribute, else its class name."""
    return str(getattr(load, "name", type(load).__name__))


def energy(sim, load_parts, v_free, omega_free, v_plus, omega_plus) -> tuple[float, float]:
    """Work done on the disks over the step (J): by each load and by the contacts.

    M (v⁺ − v⁻) = Δt F_ext + H P (SPEC §2), multiplied by the mid-step velocity
    v̄ = (v⁻ + v⁺)/2, gives KE⁺ − KE⁻ = W_loads + W_contacts exactly, with
    W_load = Δt F_load · v̄ (+ torques) and W_contacts = (v⁺ − v_free)ᵀ M v̄. For θ = 1/2 the
    positions move by Δt v̄, so W_gravity is exactly m g · Δx. Rigid, inelastic contacts with
    Coulomb and rolling friction can only dissipate (W_contacts ≤ 0); a positive value is
    energy created by the solver (the θ-scheme's push out of an overlap, an unconverged
    Gauss–Seidel) or brought in by moving lines. ``load_parts``: the loads' forces from
    :func:`free_velocity`. Sets ``sim.load_work`` {name: J} of the step; returns
    (Σ W_loads, W_contacts).
    """
    disks = sim.disks
    vbar = 0.5 * (disks.v + v_plus)
    wbar = 0.5 * (disks.omega + omega_plus)
    dt = sim.dt
    load_work = {}
    for name, f, tq in load_parts:
        load_work[name] = load_work.get(name, 0.0) + dt * (float(np.einsum("ij,ij->", f, vbar))
                                                           + float(tq @ wbar))
    sim.load_work = load_work
    contact = (float(np.einsum("i,ij,ij->", disks.mass, v_plus - v_free, vbar))
               + float(np.einsum("i,i,i->", disks.inertia, omega_plus - omega_free, wbar)))
    return sum(load_work.values()), contact


def integrate(sim, v_plus, omega_plus, line_v_minus, line_v_plus) -> None:
    """θ-method update of positions and rotations (SPEC §2 step 4); lines translate."""
    disks, lines, segs = sim.disks, sim.lines, sim.segments
    periodic = sim.periodic_x is not None
    x0, period = (sim.periodic_x[0], sim.periodic_x[1] - sim.periodic_x[0]) if periodic else (0.0, 1.0)
    integrate_kernels.update_positions(disks.x, disks.theta, disks.v, v_plus, disks.omega,
                                       omega_plus, sim.dt, sim.theta, periodic, x0, period)
    if lines.n:
        integrate_kernels.update_lines(segs.a, segs.b, segs.body, lines.displacement,
                                       line_v_minus, line_v_plus, sim.dt, sim.theta)
    disks.v = v_plus
    disks.omega = omega_plus
    lines.v = line_v_plus
    _accumulate_line_forces(sim)
    sim.t += sim.dt
    sim.n_steps += 1


def _accumulate_line_forces(sim) -> None:
    """Force of the disks on each segment over the step, N: −(N n + T t)/Δt summed."""
    c = sim.contacts
    on_line = c.kind == DISK_LINE
    n = c.normal[on_line]
    imp = c.impulse[on_line]
    force = -(imp[:, 0:1] * n + imp[:, 1:2] * np.column_stack([n[:, 1], -n[:, 0]])) / sim.dt
    seg = c.j[on_line]
    ns = sim.segments.n
    sim.segment_force = np.column_stack([np.bincount(seg, force[:, 0], ns),
                                         np.bincount(seg, force[:, 1], ns)]) if ns else np.zeros((0, 2))


def _bond_geometry(sim) -> tuple:
    b = sim.bonds
    periodic = sim.periodic_x is not None
    period = (sim.periodic_x[1] - sim.periodic_x[0]) if periodic else 1.0
    return (sim.disks.x, sim.disks.theta, sim.disks.r, sim.segments.a, sim.segments.b, b.i, b.j,
            b.kind, b.anchor_i, b.anchor_j, b.length, b.eps_n, b.eps_t, periodic, period)


def bond_rupture_fractions(sim) -> np.ndarray:
    """(b,) each bond's separation in units of its rupture ellipse, sqrt((δ_n/ε_n ℓ)² +
    (δ_t/ε_t ℓ)²): 0 as created at rest, 1 at rupture (fig. 2.17)."""
    if sim.bonds.n == 0:
        return np.zeros(0)
    return np.sqrt(bond_kernels.squared_rupture_fraction(*_bond_geometry(sim)))


def break_bonds(sim) -> int:
    """Irreversible rupture of the bonds whose material points left the ellipse (fig. 2.17)."""
    b = sim.bonds
    if b.n == 0:
        return 0
    broken = bond_kernels.broken_bonds(*_bond_geometry(sim))
    n_broken = int(broken.sum())
    if n_broken:
        b.keep(~broken)
        # contacts refer to bonds by index: renumber (broken ones become −1)
        new_index = np.cumsum(~broken) - 1
        new_index[broken] = -1
        c = sim.contacts
        has = c.bond >= 0
        c.bond[has] = new_index[c.bond[has]]
    return n_broken


def record(sim, sweeps, residual, converged, n_broken, work=(0.0, 0.0)):
    """Step statistics; divergence (NaN, runaway speed, too large a step) is raised here."""
    disks, c = sim.disks, sim.contacts
    speed2 = np.einsum("ij,ij->i", disks.v, disks.v)
    max_velocity = float(np.sqrt(speed2.max())) if disks.n else 0.0
    if not (np.isfinite(max_velocity) and np.all(np.isfinite(disks.x))
            and np.all(np.isfinite(disks.omega))):
        bad = int(np.flatnonzero(~np.isfinite(speed2) | ~np.isfinite(disks.x).all(axis=1))[:1].sum())
        raise SolverDivergedError(
            f"the solution diverged at t = {sim.t:.6g} s (step {sim.n_steps}): non-finite "
            f"velocity or position of disk {bad}; reduce dt or tighten solver.tolerance")
    if max_velocity > sim.max_velocity:
        raise SolverDivergedError(
            f"the solution diverged at t = {sim.t:.6g} s (step {sim.n_steps}): disk "
            f"{int(np.argmax(speed2))} moves at {max_velocity:.3g} m/s > max_velocity "
            f"{sim.max_velocity:.3g} m/s; reduce dt or check the loads")
    if disks.n and max_velocity * sim.dt > 0.5 * float(disks.r.min()):
        raise SolverDivergedError(
            f"at t = {sim.t:.6g} s a disk moves {max_velocity * sim.dt:.3g} m in one step, more "
            f"than half the smallest radius ({0.5 * disks.r.min():.3g} m); reduce dt below "
            f"{0.5 * disks.r.min() / max_velocity:.3g} s")
    max_overlap = 0.0
    if c.n:
        periodic = sim.periodic_x is not None
        period = (sim.periodic_x[1] - sim.periodic_x[0]) if periodic else 1.0
        gaps = integrate_kernels.contact_gaps(disks.x, disks.r, sim.segments.a, sim.segments.b,
                                              c.i, c.j, c.kind, periodic, period)
        # a bonded pair created with a gap may legitimately keep it; overlaps are what count
        max_overlap = max(0.0, float(-gaps.min()))
    stats = StepStats(t=sim.t, sweeps=int(sweeps), residual=float(residual),
                      converged=bool(converged), max_overlap=max_overlap, n_contacts=c.n,
                      n_active=int(np.count_nonzero(c.impulse[:, 0])), n_bonds=sim.bonds.n,
                      n_broken=n_broken, kinetic_energy=disks.kinetic_energy(),
                      max_velocity=max_velocity, load_work=work[0], contact_work=work[1])
    sim.stats = stats
    sim.history.rows.append(stats)
    return stats
