"""The Python API: build a scene in code, step or run it, read state, contacts and line forces.

Example: a disk of 0.5 m at rest on a floor, whose normal resultant is then its weight (N):

>>> from slidesim.loads.base import GRAVITY_M_S2
>>> from slidesim.simulation import Simulation, SolverSettings
>>> sim = Simulation(dt=1e-3, solver=SolverSettings(tolerance=1e-4))
>>> sim.add_domain("sand", mu_s=0.5), sim.add_line("floor", [(-5, 0), (5, 0)])
(0, 0)
>>> sim.set_interaction("sand", "floor", mu_s=0.3)
>>> sim.add_disks("sand", x=[(0, 0.5)], r=0.5)
slice(0, 1, None)
>>> stats = sim.run(duration=1.0)
>>> round(float(sim.line_resultant("floor").normal / (sim.disks.mass[0] * GRAVITY_M_S2)), 6)
1.0

The solver's state: the struct-of-arrays of :mod:`slidesim.state`; a step: :mod:`slidesim.step`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import numpy as np

from slidesim.engine.neighbour_list import Detector
from slidesim.errors import InputError
from slidesim.interactions import Interaction, InteractionTable
from slidesim.loads.base import DOWNWARD_GRAVITY, Gravity, Load
from slidesim import scene_edits
from slidesim import step as phases
from slidesim.state import Bonds, Contacts, Disks, LineBodies, Segments
from slidesim.step import STATE_FIELDS, StepStats  # noqa: F401  (StepStats re-exported)
from slidesim.solver_settings import SolverSettings  # also the API's import path


@dataclass
class LineResultant:
    """Resultant of the contact forces of the disks on one named line (SPEC §6).

    force: (2,) N, vector sum; normal: N, Σ over segments of the push into the segment along
    its left normal (positive in compression by disks on its left side); tangential: N, Σ along
    each segment's direction a → b.
    """

    force: np.ndarray
    normal: float
    tangential: float


@dataclass
class LineDriver:
    """How a line body moves: imposed velocity on some axes, force-driven on the others."""

    velocity: Callable[[float], np.ndarray] | None = None
    force: Callable[[float], np.ndarray] | None = None
    free_axes: tuple[bool, bool] = (False, False)


def _as_function(value) -> Callable[[float], np.ndarray]:
    if callable(value):
        return lambda t: np.asarray(value(t), float)
    constant = np.asarray(value, float)
    return lambda t: constant


@dataclass
class _History:
    rows: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        if not self.rows:
            return {f.name: np.zeros(0) for f in fields(StepStats)}
        return {f.name: np.array([getattr(s, f.name) for s in self.rows]) for f in fields(StepStats)}


def _finite_array(value, what: str, shape) -> np.ndarray:
    """``value`` as a float array shaped by ``shape(array)``; :class:`InputError` naming
    ``what`` when it does not convert, does not fit the shape, or holds NaN or infinity."""
    try:
        arr = shape(np.asarray(value, dtype=float))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what}: {exc}; give numbers of the documented shape") from None
    if arr.ndim == 0:
        if not np.isfinite(arr):
            raise InputError(f"{what} = {arr}: give a finite number")
        return arr
    bad = np.flatnonzero(~np.isfinite(arr).reshape(len(arr), -1).all(axis=1))
    if len(bad):
        raise InputError(f"{what}: item {bad[0]} has a non-finite value ({arr[bad[0]]}); "
                         "give finite numbers")
    return arr


class Simulation:
    """A 2D NSCD simulation: disks, line bodies, an interaction table, loads and a solver.

    Args:
        dt: time step Δt, s.
        theta: θ of the Moreau–Jean scheme, in [0.5, 1].
        solver: Gauss–Seidel settings.
        gravity: (2,) m/s², added as a :class:`~slidesim.loads.base.Gravity` load (None: none).
        periodic_x: (x0, x1) m, the period in x, or None.
        alert_distance: m, candidate pairs have gap below it; default 0.1 × the smallest radius,
            enlarged to 2.5 Δt × the largest speed (no pair crosses it in a step) and to the
            intact bonds' reach.
        max_velocity: m/s, a speed above it is reported as divergence.
        default_interaction: the interaction of pairs not set explicitly.
    """

    def __init__(self, dt: float, theta: float = 0.5, solver: SolverSettings | None = None,
                 gravity=DOWNWARD_GRAVITY, periodic_x: tuple[float, float] | None = None,
                 alert_distance: float | None = None, max_velocity: float = 1e3,
                 default_interaction: Interaction | None = None):
        if not (dt > 0 and np.isfinite(dt)):
            raise InputError(f"dt = {dt}: the time step must be a positive number of seconds")
        if not 0.5 <= theta <= 1.0:
            raise InputError(f"theta = {theta}: the θ-method needs 0.5 ≤ θ ≤ 1")
        if periodic_x is not None and not periodic_x[1] > periodic_x[0]:
            raise InputError("periodic_x = (x0, x1) needs x1 > x0")
        self.dt = float(dt)
        self.theta = float(theta)
        self.solver = solver or SolverSettings()
        self.periodic_x = None if periodic_x is None else (float(periodic_x[0]), float(periodic_x[1]))
        self.alert_distance = alert_distance
        self.max_velocity = float(max_velocity)
        self.time_step_control = None
        """:class:`slidesim.time_step.AdaptiveTimeStep` or None (fixed ``dt``)."""
        self.table = InteractionTable(default_interaction)
        self.disks = Disks.empty()
        self.lines = LineBodies()
        self.segments = Segments()
        self.drivers: list[LineDriver] = []
        self.contacts = Contacts.empty()
        self.bonds = Bonds()
        self.loads: list[Load] = []
        self.contact_modifiers: list[Callable[[Simulation, Contacts], None]] = []
        self.removal_listeners: list[Callable[[np.ndarray], None]] = []
        """Called with ``new_index`` after each removal of disks (:meth:`on_remove_disks`)."""
        self.t = 0.0
        self.n_steps = 0
        self.nonconverged_steps = 0
        self.history = _History()
        self.stats: StepStats | None = None
        self.load_work: dict[str, float] = {}   # J, work of each load over the last step
        self.segment_force = np.zeros((0, 2))
        self.detector = Detector()
        self.contact_updates = 0  # Σ sweeps × active contacts, for throughput figures
        if gravity is not None:
            _finite_array(gravity, "gravity (m/s²)", lambda a: a.reshape(1, 2))
            self.add_load(Gravity(gravity))

    # ------------------------------------------------------------------ building
    def add_domain(self, name: str, **interaction) -> int:
        """A group of disks (a layer / material); keyword arguments set its own interaction."""
        g = self.table.add_group(name, "domain")
        if interaction:
            self.table.set(name, name, Interaction(**interaction))
        return g

    def add_disks(self, domain: str, x, r, density=2600.0, v=None) -> slice:
        """Add disks to a domain: centres x (k, 2) m, radii r (k,) or scalar m, density (k,)
        or scalar kg/m³, velocities v (k, 2) or (2,) m/s (default at rest).

        Every value must be finite (and r, density > 0): :class:`InputError` names the first
        bad disk, here rather than as a NaN many steps later."""
        group = self.table.index(domain)
        if self.table.kinds[group] != "domain":
            raise InputError(f"{domain!r} is a line, not a domain")
        where = f"add_disks({domain!r})"
        x_arr = _finite_array(x, f"{where}: centres x", lambda a: a.reshape(-1, 2))
        k = len(x_arr)
        shape_of = {"radii r": (k,), "density": (k,), "velocities v": (k, 2)}
        checked = {}
        for name, value in (("radii r", r), ("density", density), ("velocities v", v)):
            if value is None:
                continue
            checked[name] = _finite_array(
                value, f"{where}: {name}", lambda a, s=shape_of[name]: np.broadcast_to(a, s))
        for name, unit in (("radii r", "m"), ("density", "kg/m³")):
            bad = np.flatnonzero(checked[name] <= 0)
            if len(bad):
                raise InputError(f"{where}: {name} of disk {bad[0]} is {checked[name][bad[0]]:g}; "
                                 f"give a positive value in {unit}")
        return self.disks.append(x_arr, checked["radii r"], checked["density"], group,
                                 checked.get("velocities v"))

    def add_line(self, name: str, points, **interaction) -> int:
        """A named rigid line (polyline of ≥ 2 points, m), fixed until :meth:`drive_line`.

        Keyword arguments (the fields of :class:`Interaction`) are the line's own law: the law
        of its pairs with every domain, added before or after it, that :meth:`set_interaction`
        does not set (docs/api.md, "The interaction table")."""
        pts = _finite_array(points, f"line {name!r}: points", lambda a: a)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise InputError(f"line {name!r}: points must be a list of ≥ 2 (x, y) pairs")
        seglen = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(seglen <= 0):
            raise InputError(f"line {name!r}: two consecutive points coincide")
        group = self.table.add_group(name, "line")
        body = self.lines.n
        self.lines.names.append(name)
        self.lines.v = np.vstack([self.lines.v, np.zeros((1, 2))])
        self.lines.inv_mass = np.vstack([self.lines.inv_mass, np.zeros((1, 2))])
        self.lines.force = np.vstack([self.lines.force, np.zeros((1, 2))])
        self.lines.displacement = np.vstack([self.lines.displacement, np.zeros((1, 2))])
        self.lines.group = np.append(self.lines.group, np.int32(group))
        self.segments.a = np.vstack([self.segments.a, pts[:-1]])
        self.segments.b = np.vstack([self.segments.b, pts[1:]])
        self.segments.body = np.concatenate([self.segments.body,
                                             np.full(len(pts) - 1, body, np.int32)])
        self.segment_force = np.zeros((self.segments.n, 2))
        self.drivers.append(LineDriver())
        if interaction:
            self.table.set(name, name, Interaction(**interaction))
        return body

    def remove_line(self, name: str) -> None:
        """Remove a line: its segments, their contacts and bonds, and its interactions (its
        name is free again). A load or contact modifier that acts on the line (its ``line``
        attribute names it, e.g. a :class:`~slidesim.loads.line_strength.LineStrength`) must
        be removed first: :class:`InputError` otherwise."""
        body = self.line_index(name)
        users = [type(o).__name__ for o in (*self.loads, *self.contact_modifiers)
                 if getattr(o, "line", None) == name]
        if users:
            raise InputError(f"remove_line({name!r}): {', '.join(sorted(set(users)))} acts on "
                             "this line; remove it from sim.loads and sim.contact_modifiers first")
        scene_edits.remove_line(self, body)

    def line_index(self, name: str) -> int:
        try:
            return self.lines.names.index(name)
        except ValueError:
            raise KeyError(f"unknown line {name!r}; known lines: {', '.join(self.lines.names) or 'none'}") from None

    def drive_line(self, name: str, velocity=(0.0, 0.0), force=None, mass: float | None = None,
                   free_axes: tuple[bool, bool] = (False, False)) -> None:
        """Move a line: imposed ``velocity`` (m/s, (2,) or a function of t) on the axes not in
        ``free_axes``; on the free axes it is force-driven with ``mass`` (kg) under ``force``
        (N, (2,) or a function of t) plus the contact forces."""
        body = self.line_index(name)
        free = tuple(bool(a) for a in free_axes)
        if any(free):
            if mass is None or not mass > 0:
                raise InputError(f"drive_line({name!r}): a force-driven axis needs mass > 0 kg")
            if force is None:
                raise InputError(f"drive_line({name!r}): a force-driven axis needs a force")
        self.lines.inv_mass[body] = [1.0 / mass if f else 0.0 for f in free]
        self.drivers[body] = LineDriver(_as_function(velocity),
                                        None if force is None else _as_function(force), free)

    def set_interaction(self, a: str, b: str, interaction: Interaction | None = None, **params) -> None:
        """Set the contact law of the pair of groups (a, b): an Interaction or its fields."""
        self.table.set(a, b, interaction if interaction is not None else Interaction(**params))

    def add_load(self, load: Load) -> None:
        self.loads.append(load)

    def mark_reference(self) -> None:
        """Displacements (``displacement()``) are measured from the current positions."""
        self.disks.x_ref = self.disks.x.copy()

    def displacement(self) -> np.ndarray:
        """(n,) m, distance of each disk from its reference position."""
        d = self.disks.x - self.disks.x_ref
        if self.periodic_x is not None:
            period = self.periodic_x[1] - self.periodic_x[0]
            d[:, 0] -= period * np.round(d[:, 0] / period)
        return np.linalg.norm(d, axis=1)

    def create_bonds(self) -> int:
        """Cement every pair whose gap is below δ_cre ℓ and whose interaction has σ_a > 0.

        ℓ is r_i + r_j for two disks and 2 r_i for a disk on a line (so that a row of touching
        disks on a line gives A* ≈ σ_a, SPEC §3). Pairs of different domains have σ_a = 0 by
        default. Existing bonds are kept. Returns the number of bonds created.
        """
        return scene_edits.create_bonds(self)

    def bond_rupture_fractions(self) -> np.ndarray:
        """(b,) how far each bond is from rupture: its separation in units of the rupture
        ellipse, 0 as created at rest, 1 at rupture (fig. 2.17)."""
        return phases.bond_rupture_fractions(self)

    def remove_disks(self, mask) -> int:
        """Remove the disks where ``mask`` is true (erosion); returns how many.

        Bonds, contacts (warm start), the loads and contact modifiers with a ``remap`` method
        and then the :meth:`on_remove_disks` listeners follow the renumbering."""
        return scene_edits.remove_disks(self, np.asarray(mask, bool))

    def on_remove_disks(self, listener: Callable[[np.ndarray], None]) -> Callable[[], None]:
        """Call ``listener(new_index)`` after every removal of disks, for per-disk state kept
        outside the loads and contact modifiers (the run's recorder, say): ``new_index`` is
        (n_before,) int, the new index of each disk, −1 where it was removed. Returns a function
        that unregisters the listener.

        >>> sim = Simulation(dt=1e-3, gravity=None)
        >>> _ = sim.add_domain("sand")
        >>> _ = sim.add_disks("sand", x=[(0, 0), (2, 0), (4, 0)], r=0.5)
        >>> kept = []
        >>> stop = sim.on_remove_disks(lambda new_index: kept.append(new_index.tolist()))
        >>> sim.remove_disks([False, True, False])
        1
        >>> kept
        [[0, -1, 1]]
        >>> stop()
        """
        self.removal_listeners.append(listener)

        def unregister() -> None:
            self.removal_listeners[:] = [f for f in self.removal_listeners if f is not listener]

        return unregister

    # ------------------------------------------------------------------ running
    def step(self) -> StepStats:
        """Advance one time step (the phases of :func:`slidesim.step.step`)."""
        stats = phases.step(self)
        if not stats.converged:
            self.nonconverged_steps += 1
            if self.nonconverged_steps == 1:
                warnings.warn(f"Gauss–Seidel did not converge at t = {stats.t:.6g} s "
                              f"(residual {stats.residual:.3g} after {stats.sweeps} sweeps); "
                              "further non-converged steps are counted in nonconverged_steps",
                              RuntimeWarning, stacklevel=2)
        return stats

    def run(self, duration: float | None = None, steps: int | None = None,
            until: Callable[[Simulation], bool] | None = None,
            callback: Callable[[Simulation], None] | None = None, every: int = 1) -> StepStats | None:
        """Step for ``duration`` s or ``steps`` steps, or until ``until(sim)`` is true;
        ``callback(sim)`` is called every ``every`` steps."""
        if duration is None and steps is None and until is None:
            raise InputError("run(): give duration, steps or until")
        n = steps if steps is not None else (
            int(round(duration / self.dt)) if duration is not None else None)
        k = 0
        while n is None or k < n:
            self.step()
            k += 1
            if callback is not None and k % every == 0:
                callback(self)
            if until is not None and until(self):
                break
        return self.stats

    # ------------------------------------------------------------------ reading
    def contact_forces(self) -> np.ndarray:
        """(c, 3) effective forces of the current contacts r/Δt (2.46): N, N, N·m."""
        return self.contacts.forces(self.dt)

    def line_resultant(self, name: str) -> LineResultant:
        """Resultant of the disks' forces on a named line over the last step."""
        return self.line_resultants([name])[name]

    def line_resultants(self, names) -> dict[str, LineResultant]:
        """:meth:`line_resultant` of each named line (the segments' frames computed once)."""
        force, out = self.segment_force, {}  # N, on each segment
        normal = np.einsum("ij,ij->i", force, self.segments.normals())
        tangential = np.einsum("ij,ij->i", force, self.segments.tangents())
        for name in names:
            sel = self.segments.body == self.line_index(name)
            out[name] = LineResultant(force[sel].sum(axis=0), float(-np.sum(normal[sel])),
                                      float(np.sum(tangential[sel])))
        return out

    def kinetic_energy(self) -> float:
        return self.disks.kinetic_energy()

    def history_arrays(self) -> dict[str, np.ndarray]:
        """Per-step statistics since the start, as arrays (one entry per StepStats field)."""
        return self.history.arrays()

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Every dynamic array needed to continue bit-for-bit (with the same static scene)."""
        out = {}
        for owner, names in STATE_FIELDS.items():
            obj = getattr(self, owner)
            for name in names:
                out[f"{owner}.{name}"] = np.array(getattr(obj, name), copy=True)
        out["clock"] = np.array([self.t, self.n_steps, self.nonconverged_steps,
                                 self.contact_updates], float)
        out["dt"] = np.array([self.dt])  # changes from step to step with an adaptive Δt
        return out

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for owner, names in STATE_FIELDS.items():
            obj = getattr(self, owner)
            for name in names:
                setattr(obj, name, np.array(state[f"{owner}.{name}"], copy=True))
        t, n_steps, nonconv, updates = state["clock"]
        self.t, self.n_steps = float(t), int(n_steps)
        self.nonconverged_steps, self.contact_updates = int(nonconv), int(updates)
        if "dt" in state:
            self.dt = float(state["dt"][0])
