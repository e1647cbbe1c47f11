"""Relaxation of a deposited slope under gravity to static equilibrium (SPEC §4, thesis 5.2).

A geometric deposit is dense but not in equilibrium. :func:`relax` steps the simulation with
plain NSCD (no damping, no bonds, the case's Δt, θ and solver) and stops at the first instant
where the **relaxation criterion** has held at every step over a window:

* every disk is slower than ``max_velocity`` (m/s), and
* the kinetic energy is below ``kinetic_energy_ratio`` × its peak since the relaxation began
  (the case's ``run.preparation.relaxation`` fields; the ratio is to the peak, so the criterion
  cannot be met before the packing has started to move: the first steps have KE = peak),

both at every step during the last ``window`` seconds of simulated time. The cap is
``max_time`` (s of simulated time): reaching it is reported as *not reached* — the report says
so, :func:`relax` warns (:class:`RelaxationWarning`), and ``raise_if_not_reached`` makes it an
error — never silently.

The report also gives KE / (W ⟨d⟩), the kinetic energy in units of the work of the total weight
W over one mean diameter, a size-independent measure of how still the packing is.

A slope whose static equilibrium relies on cemented lines (SR at 16.7° under a 21° slab: its
cohesion, table 5.2) cannot settle without bonds: it slides away. :func:`relax_slope` therefore
relaxes in two stages (docs/preparation.md):

1. **settle** — no bonds; the lines that will be cemented (line × domain σ_a > 0) get
   μ_s = max(μ_s, ``settle_line_mu_s``) (default 1.0) in place of their missing cohesion; the
   other pairs keep their parameters. Plain NSCD until the criterion.
2. **bond and equilibrate** — the case's interactions are restored, ``sim.create_bonds()``
   cements the settled contacts, and plain NSCD runs again until the same criterion: the final
   state is a static equilibrium of the real, bonded model. Bonds that break on the way are
   counted in the report (they are not re-created).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from slidesim.analysis.networks import coordination_number
from slidesim.errors import RelaxationFailedError
from slidesim.loads.base import GRAVITY_M_S2
from slidesim.state import DISK_DISK

DEFAULT_WINDOW_S = 0.25
"""s, the criterion must hold at every step for this long (at least MIN_WINDOW_STEPS steps)."""
MIN_WINDOW_STEPS = 10


class RelaxationWarning(RuntimeWarning):
    """The relaxation reached max_time before the criterion: the scene is not in equilibrium."""


RelaxationNotReachedError = RelaxationFailedError
"""Raised by :func:`relax` with ``raise_if_not_reached`` when max_time is reached first."""


@dataclass(frozen=True)
class RelaxationCriterion:
    """When a packing counts as relaxed (see the module docstring).

    Attributes:
        max_velocity: m/s, every disk slower than this.
        kinetic_energy_ratio: KE below this fraction of its peak during the relaxation.
        max_time: s of simulated time, the cap.
        window: s of simulated time over which both conditions must hold at every step
            (at least ``MIN_WINDOW_STEPS`` steps).
    """

    max_velocity: float = 0.01
    kinetic_energy_ratio: float = 1e-4
    max_time: float = 60.0
    window: float = DEFAULT_WINDOW_S

    def __post_init__(self):
        for name in ("max_velocity", "kinetic_energy_ratio", "max_time", "window"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ValueError(f"RelaxationCriterion.{name} = {value!r}: must be a positive number")

    @classmethod
    def from_case(cls, case, window: float = DEFAULT_WINDOW_S) -> "RelaxationCriterion":
        """The criterion of ``case.run.preparation.relaxation``."""
        spec = case.run.preparation.relaxation
        return cls(max_velocity=spec.max_velocity_m_s,
                   kinetic_energy_ratio=spec.kinetic_energy_ratio,
                   max_time=spec.max_time_s, window=window)


@dataclass
class RelaxationReport:
    """What the relaxation reached.

    reached: the criterion held over its window before max_time; reason: one line saying why it
    stopped; time_s: simulated time of the relaxation (s); steps; wall_time_s;
    kinetic_energy_j and peak_kinetic_energy_j (J, per metre of slice); kinetic_energy_ratio
    (final / peak); ke_per_weight_diameter: KE / (W ⟨d⟩) (dimensionless); max_velocity_m_s;
    solid_fraction: disk area / area of the packing (its closed outline, see
    :func:`packing_solid_fraction`); coordination: mean number of load-bearing contacts per disk
    (disk–disk counted at both disks, disk–line once; Z); max_overlap_m; nonconverged_steps of
    the Gauss–Seidel solver; mean_sweeps per step; n_disks; criterion (the fields used).
    """

    reached: bool
    reason: str
    time_s: float
    steps: int
    wall_time_s: float
    kinetic_energy_j: float
    peak_kinetic_energy_j: float
    kinetic_energy_ratio: float
    ke_per_weight_diameter: float
    max_velocity_m_s: float
    solid_fraction: float
    coordination: float
    max_overlap_m: float
    nonconverged_steps: int
    mean_sweeps: float
    n_disks: int
    criterion: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "RelaxationReport":
        return cls(**d)

    def summary(self) -> str:
        state = "relaxed" if self.reached else "NOT RELAXED"
        return (f"{state}: {self.reason}; t = {self.time_s:.3g} s in {self.steps} steps "
                f"({self.wall_time_s:.1f} s wall), KE = {self.kinetic_energy_j:.3g} J "
                f"({self.kinetic_energy_ratio:.2g} of peak, KE/(W<d>) = "
                f"{self.ke_per_weight_diameter:.2g}), max v = {self.max_velocity_m_s:.3g} m/s, "
                f"ν = {self.solid_fraction:.3f}, Z = {self.coordination:.2f}")


# ------------------------------------------------------------------------------ measures
def bond_counts(sim) -> dict[str, int]:
    """Intact bonds by kind: "disk_disk" and "line:<name>" per line body."""
    b = sim.bonds
    out = {"disk_disk": int(np.count_nonzero(b.kind == DISK_DISK))}
    on_line = b.kind != DISK_DISK
    bodies = sim.segments.body[b.j[on_line]] if np.any(on_line) else np.zeros(0, int)
    for k, name in enumerate(sim.lines.names):
        out[f"line:{name}"] = int(np.count_nonzero(bodies == k))
    return out


def packing_solid_fraction(x: np.ndarray, r: np.ndarray) -> float:
    """Σ πr² / area of the packing's outline.

    The outline is the morphological closing of the union of the disks with a radius s = ⟨r⟩:
    the disks grown by s, united, shrunk by s. Pores (smaller than a grain) are filled, the
    free surface and the walls are followed to within ~s; the result is the bulk solid fraction
    of a packing whose container is not known (e.g. after it settled away from its polygon).
    """
    import shapely

    if len(r) == 0:
        return 0.0
    s = float(np.mean(r))
    grown = shapely.buffer(shapely.points(np.asarray(x)), np.asarray(r) + s, quad_segs=8)
    outline = shapely.union_all(grown).buffer(-s, quad_segs=8)
    return float(np.sum(np.pi * r**2) / outline.area) if outline.area > 0 else 0.0


def _weight_diameter(sim) -> float:
    g = GRAVITY_M_S2
    for load in sim.loads:
        if hasattr(load, "g"):
            g = float(np.linalg.norm(load.g)) or g
    return float(np.sum(sim.disks.mass)) * g * float(np.mean(2.0 * sim.disks.r))


# ------------------------------------------------------------------------------ relaxation
def relax(sim, criterion: RelaxationCriterion,
          progress: Callable[[dict], None] | None = None, progress_every: int = 50,
          raise_if_not_reached: bool = False, measure_solid_fraction: bool = True,
          reference_peak: float = 0.0) -> RelaxationReport:
    """Step ``sim`` until the relaxation criterion holds over its window, or ``max_time``.

    ``progress(info)`` is called every ``progress_every`` steps and at the end with ``info`` =
    {"t", "steps", "kinetic_energy", "ke_ratio", "max_velocity", "sweeps", "quiet_s",
    "wall_s"}. Returns the :class:`RelaxationReport`; see the module docstring for the
    criterion and what "not reached" does. ``reference_peak`` (J): the peak KE starts at this
    value instead of 0, so that a scene already at rest (a final check after an earlier stage)
    is judged against the earlier stage's peak rather than its own first steps.
    """
    if sim.disks.n == 0:
        raise ValueError("relax(): the simulation has no disks")
    start_wall = time.perf_counter()
    t0, steps0, nonconv0 = sim.t, sim.n_steps, sim.nonconverged_steps
    window_steps = max(MIN_WINDOW_STEPS, int(math.ceil(criterion.window / sim.dt - 1e-9)))
    max_steps = int(math.ceil(criterion.max_time / sim.dt - 1e-9))
    peak = float(reference_peak)
    quiet = 0
    sweeps_total = 0
    steps = 0
    stats = None
    reached = False
    while steps < max_steps:
        stats = sim.step()
        steps += 1
        sweeps_total += stats.sweeps
        ke = stats.kinetic_energy
        peak = max(peak, ke)
        still = (stats.max_velocity < criterion.max_velocity
                 and peak > 0 and ke < criterion.kinetic_energy_ratio * peak)
        quiet = quiet + 1 if still else 0
        if progress is not None and steps % progress_every == 0:
            progress(_info(sim, stats, peak, quiet, steps, start_wall))
        if quiet >= window_steps:
            reached = True
            break
    ke = stats.kinetic_energy
    if reached:
        reason = (f"max v < {criterion.max_velocity:g} m/s and KE < "
                  f"{criterion.kinetic_energy_ratio:g} × peak over {window_steps} steps "
                  f"({window_steps * sim.dt:.3g} s)")
    else:
        reason = (f"max_time {criterion.max_time:g} s reached before the criterion: max v = "
                  f"{stats.max_velocity:.3g} m/s (limit {criterion.max_velocity:g}), KE/peak = "
                  f"{(ke / peak if peak > 0 else float('nan')):.3g} (limit "
                  f"{criterion.kinetic_energy_ratio:g})")
    solid = packing_solid_fraction(sim.disks.x, sim.disks.r) if measure_solid_fraction else float("nan")
    report = RelaxationReport(
        reached=reached, reason=reason, time_s=sim.t - t0, steps=sim.n_steps - steps0,
        wall_time_s=time.perf_counter() - start_wall, kinetic_energy_j=ke,
        peak_kinetic_energy_j=peak, kinetic_energy_ratio=ke / peak if peak > 0 else 0.0,
        ke_per_weight_diameter=ke / _weight_diameter(sim), max_velocity_m_s=stats.max_velocity,
        solid_fraction=solid, coordination=coordination_number(sim, compressive=True),
        max_overlap_m=stats.max_overlap, nonconverged_steps=sim.nonconverged_steps - nonconv0,
        mean_sweeps=sweeps_total / max(steps, 1), n_disks=sim.disks.n,
        criterion=asdict(criterion))
    if progress is not None:
        progress(_info(sim, stats, peak, quiet, steps, start_wall))
    if not reached:
        message = f"relaxation NOT reached: {report.summary()}"
        if raise_if_not_reached:
            raise RelaxationNotReachedError(message + "; raise run.preparation.relaxation."
                                            "max_time_s or loosen the criterion")
        warnings.warn(message, RelaxationWarning, stacklevel=2)
    return report


def _info(sim, stats, peak, quiet, steps, start_wall) -> dict:
    return {"t": sim.t, "steps": steps, "kinetic_energy": stats.kinetic_energy,
            "ke_ratio": stats.kinetic_energy / peak if peak > 0 else 0.0,
            "max_velocity": stats.max_velocity, "sweeps": stats.sweeps,
            "quiet_s": quiet * sim.dt, "wall_s": time.perf_counter() - start_wall}


# ------------------------------------------------------------------------------ slopes
SETTLE_LINE_MU_S = 1.0
"""μ_s of the cemented lines (σ_a > 0) during the settling stage of the "settle_then_bond"
method of :func:`relax_slope`."""

METHODS = ("creep", "settle_then_bond")
CREEP_SPEED_FACTOR = 0.25
"""Default creep speed of :func:`relax_slope` "creep": this × the criterion's max_velocity
(mean disk speed; quick.yaml: 0.005 m/s gives SR at 0.995 of μN', 0.02 m/s at 0.986)."""
CREEP_PRE_SETTLE_S = 4.0
"""s, the sticky settle before the slab is cemented ("creep", as used by prepare): the deposit's
collapse (KE peak at ≈ 0.8 s in quick.yaml, ≈ 0.35 s in full.yaml) is over, and bonds created
then survive it (bonded on the deposit itself, 2 338 of quick.yaml's 2 778 slab bonds break)."""
CREEP_RAMP_S = 4.0
"""s, the time over which the lines' μ_s would return to their own values at creep speed."""
CREEP_RAMP_CAP = 20
"""The ramp gives up after this many × ``ramp_s`` of simulated time with the lines' μ_s still
above their own (the slab keeps creeping: it has no frictional equilibrium on its lines)."""
CREEP_STALL_RAMPS = 2
"""The ramp is also stalled once its progress f (0 at the start values, 1 at the lines' own)
has not risen ``CREEP_STALL_PROGRESS`` above its best for this many × ``ramp_s``: it advances at
less than ``CREEP_STALL_PROGRESS`` / ``CREEP_STALL_RAMPS`` (1/20) of its own rate, or dithers
(full.yaml at 160 sweeps a step: f 0.63–0.66 from ≈ 6 s into the ramp on; at 80 sweeps a step
it slowed down: 0.54 to 0.68 from 6 to 10.6 s into the ramp, a rate of 0.24 per 2 ramp_s, and
it was still above the lines' own values at the 80 s cap)."""
CREEP_STALL_PROGRESS = 0.1
"""Progress of f (fraction of the ramp's range) that counts as the ramp still advancing."""
CREEP_HOLD_MARGIN = 0.1
"""On a stalled ramp, the lines are held this fraction of the ramp's range stickier than the
least sticky μ_s of its last ``ramp_s`` while the slab comes to rest and is cemented."""
"""The preparation orders of :func:`relax_slope` (docs/preparation.md)."""


def line_mobilisation(sim) -> dict[str, float]:
    """|T| / (μ_s N) of every line carrying a compressive resultant N > 0 over the last step.

    T, N: :meth:`Simulation.line_resultant` (contact forces of the disks on the line, bonds
    included); μ_s: the largest μ_s of the line's interactions with the domains. 1 means the
    line's friction is fully used (a cohesionless line at its Coulomb limit); above 1 only with
    cohesion.
    """
    table = sim.table
    domains = [n for n, k in zip(table.names, table.kinds) if k == "domain"]
    out = {}
    for name in sim.lines.names:
        mu = max((table.get(name, d).mu_s for d in domains), default=0.0)
        res = sim.line_resultant(name)
        if mu > 0 and res.normal > 0:
            out[name] = float(abs(res.tangential) / (mu * res.normal))
    return out


@dataclass
class SlopeRelaxation:
    """The stages of :func:`relax_slope`.

    method: "settle_then_bond" or "creep". settle: report of the first relaxation stage
    ("settle_then_bond": no bonds, cemented lines sticky; "creep": the slab's internal bonds,
    no disk–line bonds, the true parameters); equilibrate: report of the bonded stage (None if
    skipped; "creep": the final equilibrium check after the disk–line bonds);
    bonds_created (all stages); bonds_broken (all stages after their bonds were created);
    settle_line_mu_s: the μ_s of the cemented lines while settling ("settle_then_bond"), by
    line name; bonds_created_by_kind, bonds_final_by_kind: counts by kind
    (:func:`bond_counts`) after every bond was created and at the end; pre_settle_s ("creep"):
    simulated time of plain frictional settling, no bonds, before the slab was cemented (0: on
    the deposit); mobilisation: :func:`line_mobilisation` at the end of each stage
    ("settle", "equilibrate"); cemented_at_mu_s ("creep"): by line, the μ_s the cemented lines
    were held at while the slab came to rest and their disk–line bonds formed, when the ramp
    stalled above their own μ_s (empty: cemented at their own μ_s).
    """

    settle: RelaxationReport
    equilibrate: RelaxationReport | None
    bonds_created: int
    bonds_broken: int
    settle_line_mu_s: dict = field(default_factory=dict)
    bonds_created_by_kind: dict = field(default_factory=dict)
    bonds_final_by_kind: dict = field(default_factory=dict)
    method: str = "settle_then_bond"
    pre_settle_s: float = 0.0
    mobilisation: dict = field(default_factory=dict)
    cemented_at_mu_s: dict = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.settle.reached and (self.equilibrate is None or self.equilibrate.reached)

    @property
    def final(self) -> RelaxationReport:
        return self.equilibrate if self.equilibrate is not None else self.settle

    def summary(self) -> str:
        first = "creep (slab bonds)" if self.method == "creep" else "settle"
        text = f"{first}: {self.settle.summary()}; {self.bonds_created} bonds created"
        if self.cemented_at_mu_s:
            held = ", ".join(f"{k} {v:.4g}" for k, v in self.cemented_at_mu_s.items())
            text += f" (friction ramp stalled: lines cemented at μ_s {held})"
        if self.equilibrate is not None:
            text += (f"; equilibrate: {self.equilibrate.summary()}; {self.bonds_broken} bonds "
                     "broke")
        return text

    def as_dict(self) -> dict:
        return {"reached": self.reached, "method": self.method, "settle": self.settle.as_dict(),
                "equilibrate": None if self.equilibrate is None else self.equilibrate.as_dict(),
                "bonds_created": self.bonds_created, "bonds_broken": self.bonds_broken,
                "settle_line_mu_s": dict(self.settle_line_mu_s),
                "bonds_created_by_kind": dict(self.bonds_created_by_kind),
                "bonds_final_by_kind": dict(self.bonds_final_by_kind),
                "pre_settle_s": self.pre_settle_s,
                "mobilisation": {k: dict(v) for k, v in self.mobilisation.items()},
                "cemented_at_mu_s": dict(self.cemented_at_mu_s)}

    @classmethod
    def from_dict(cls, d: dict) -> "SlopeRelaxation":
        eq = d.get("equilibrate")
        return cls(RelaxationReport.from_dict(d["settle"]),
                   None if eq is None else RelaxationReport.from_dict(eq),
                   int(d["bonds_created"]), int(d["bonds_broken"]), dict(d["settle_line_mu_s"]),
                   dict(d["bonds_created_by_kind"]), dict(d["bonds_final_by_kind"]),
                   str(d.get("method", "settle_then_bond")), float(d.get("pre_settle_s", 0.0)),
                   {k: dict(v) for k, v in d.get("mobilisation", {}).items()},
                   dict(d.get("cemented_at_mu_s", {})))


def relax_slope(sim, criterion: RelaxationCriterion, settle_line_mu_s: float = SETTLE_LINE_MU_S,
                equilibrate: bool = True,
                progress: Callable[[str, dict], None] | None = None,
                raise_if_not_reached: bool = False, dt: float | None = None,
                method: str = "settle_then_bond", pre_settle_s: float = 0.0,
                ramp_s: float = 0.0, creep_speed: float | None = None,
                cement_lines=None) -> SlopeRelaxation:
    """Relax a deposited slope to a cemented static equilibrium (docs/preparation.md).

    ``sim`` as built by :func:`slidesim.scene.build.build_simulation` (no bonds yet). The
    cemented lines are the line groups whose interaction with some domain has σ_a > 0.

    ``method`` "settle_then_bond": settle without bonds, the cemented lines sticky
    (μ_s = max(μ_s, ``settle_line_mu_s``)); restore, ``sim.create_bonds()``, and
    (``equilibrate``) relax the bonded scene again.

    ``method`` "creep" (the slab creeps down its lines until it is held, then its lines are
    cemented at rest): optionally ``pre_settle_s`` s of plain NSCD without bonds; the
    disk–disk bonds within domains (the cemented slab); relaxation with the true parameters and
    no disk–line bond (the lines at their friction limit wherever the slab slid); at rest, the
    disk–line bonds of the cemented lines; (``equilibrate``) a final equilibrium check, judged
    against the peak KE of the creep stage.

    ``progress(stage, info)``: stage "relax" (``info["stage"]`` "pre_settle", "settle", "creep" or
    "equilibrate", plus the dict of :func:`relax`) or "bonds". Each relaxation stage has the
    whole ``criterion`` (its own max_time). Not reaching it warns (or raises) as :func:`relax`.
    ``dt`` (s): relax every stage with this time step instead of ``sim.dt``; ``sim.dt`` is
    restored at the end and the contact impulses (the warm start) are rescaled to it.
    ``cement_lines`` ("creep"): the lines whose disk–line bonds form at rest (None: every
    cemented line); the others start at their residual, friction-only strength.
    """
    if method not in METHODS:
        raise ValueError(f"relaxation method {method!r}: one of {', '.join(METHODS)}")
    if not pre_settle_s >= 0:
        raise ValueError(f"pre_settle_s = {pre_settle_s}: must be >= 0 s")
    run_dt = sim.dt
    if dt is not None:
        if not dt > 0:
            raise ValueError(f"relaxation dt = {dt}: must be > 0 s")
        sim.dt = float(dt)
    try:
        if method == "creep":
            return _relax_creep(sim, criterion, equilibrate, progress, raise_if_not_reached,
                                pre_settle_s, settle_line_mu_s, ramp_s,
                                creep_speed if creep_speed is not None
                                else CREEP_SPEED_FACTOR * criterion.max_velocity, cement_lines)
        return _relax_slope(sim, criterion, settle_line_mu_s, equilibrate, progress,
                            raise_if_not_reached)
    finally:
        if sim.dt != run_dt:
            sim.contacts.impulse *= run_dt / sim.dt
            sim.dt = run_dt


def _domains(table) -> list[str]:
    return [n for n, k in zip(table.names, table.kinds) if k == "domain"]


def create_bonds_warm(sim) -> int:
    """``sim.create_bonds()`` keeping the contacts' warm-start impulses.

    ``create_bonds`` empties the contact list (its bond indices change), so the next step's
    Gauss–Seidel starts from zero impulses. A packing at rest on a line at its friction limit
    is not held by that first, cold-started solution (to the solver's tolerance): measured on
    quick.yaml, the slab resting on SR picks up KE 1.6e4 J in the first step and 8.5e6 J
    (max v 1.8 m/s) over the next 1.2 s, against a KE that keeps falling (63 → 6 J) with the
    warm start kept. The contacts are therefore put back, their bond indices re-attached by
    pair key (the next detection does the same).
    """
    contacts = sim.contacts
    created = sim.create_bonds()
    if contacts.n:
        bond = np.full(contacts.n, -1, np.int32)
        if sim.bonds.n:
            where = np.minimum(np.searchsorted(contacts.key, sim.bonds.key), contacts.n - 1)
            found = contacts.key[where] == sim.bonds.key
            bond[where[found]] = np.flatnonzero(found).astype(np.int32)
        contacts.bond = bond
        sim.contacts = contacts
    return created


def _create_bonds_of(sim, kind: str | None = None, lines=None) -> int:
    """:func:`create_bonds_warm` restricted to "disk_disk" or "disk_line" pairs (σ_a of the
    other pairs is set to 0 for the call and restored); None: every pair. ``lines`` (with
    "disk_line"): only these lines' bonds (None: every line)."""
    from slidesim.interactions import Interaction

    table = sim.table
    domains = _domains(table)
    if kind is None:
        others = []
    elif kind == "disk_disk":
        others = [(line, d) for line in sim.lines.names for d in domains]
    else:
        others = [(a, b) for i, a in enumerate(domains) for b in domains[i:]]
        if lines is not None:
            others += [(line, d) for line in sim.lines.names if line not in lines
                       for d in domains]
    saved = {}
    for a, b in others:
        inter = table.get(a, b)
        if inter.sigma_a > 0:
            saved[(a, b)] = inter
            table.set(a, b, Interaction(**{**inter.__dict__, "sigma_a": 0.0}))
    try:
        return create_bonds_warm(sim)
    finally:
        for (a, b), inter in saved.items():
            table.set(a, b, inter)


def _stick_lines(sim, mu_s: float) -> dict:
    """μ_s = max(μ_s, ``mu_s``) on the cemented lines (line × domain σ_a > 0); returns the
    original interactions, for :func:`_restore`."""
    from slidesim.interactions import Interaction

    table = sim.table
    original = {}
    for line in sim.lines.names:
        for domain in _domains(table):
            inter = table.get(line, domain)
            if inter.sigma_a > 0 and inter.mu_s < mu_s:
                original[(line, domain)] = inter
                table.set(line, domain, Interaction(**{**inter.__dict__, "mu_s": mu_s}))
    return original


def _restore(sim, original: dict) -> None:
    for (a, b), inter in original.items():
        sim.table.set(a, b, inter)


class RampProgress:
    """Whether the creep ramp of :func:`_ramp_line_friction` has stalled, from its progress f.

    ``stalled(f)`` is called once per step with the step's f (0: the start values, 1: the
    lines' own; ``n_full`` steps make a whole ramp). Stalled, while f < 1:

    * **plateau** — f once advanced (by ``CREEP_STALL_PROGRESS``) and has not risen
      ``CREEP_STALL_PROGRESS`` above its best for ``CREEP_STALL_RAMPS`` × ``n_full`` steps: it
      dithers (a slab that keeps creeping at that friction). A slab still settling at the
      ramp's start holds f at 0 without a plateau;
    * **cap** — ``CREEP_RAMP_CAP`` × ``n_full`` steps in all.
    """

    def __init__(self, n_full: int):
        self.n_full = int(n_full)
        self.steps = 0
        self.best = 0.0          # highest f that counted as progress
        self.best_step = -1      # its step (-1: no progress yet)

    def stalled(self, f: float) -> bool:
        self.steps += 1
        if f >= self.best + CREEP_STALL_PROGRESS:
            self.best, self.best_step = f, self.steps
        if f >= 1.0:
            return False
        plateau = (self.best_step >= 0
                   and self.steps - self.best_step >= CREEP_STALL_RAMPS * self.n_full)
        return plateau or self.steps >= CREEP_RAMP_CAP * self.n_full


def _ramp_line_friction(sim, original: dict, ramp_s: float, notify,
                        creep_speed: float) -> tuple[float, dict]:
    """Bring the stuck lines' μ_s back down to ``original`` while the slab creeps; returns the
    peak KE and, if the ramp stalled, the μ_s to hold each line at (else {}). The lines' μ_s
    starts at the friction each line uses now (|T|/N, at least its own μ_s) and moves toward
    its own value by (start − own) Δt / ``ramp_s`` per step while the mean disk speed is below
    ``creep_speed`` (m/s), and back up by the same amount while it is above (never above the
    start), until every line is at its own μ_s; then they are restored.

    Why: a slab released at once slides, hits its buttress and stops by impact. The impact
    loads the buttress more than the statics need, and the (statically indeterminate) rigid
    packing keeps that share, leaving the line below its friction limit (quick.yaml: SR at
    0.90 of μN'). Lowered slowly, with the slab held to a creep, the friction lets it arrive on
    its buttress at rest, and every further decrease of μ_s is taken up by the buttress with the
    line at its new limit.

    Stall: a slab that has no frictional equilibrium at its lines' own μ_s (full.yaml: limit
    equilibrium without SR's cohesion gives FS = 1.0002) keeps creeping and the ramp dithers
    above the lines' values. Once f has not risen ``CREEP_STALL_PROGRESS`` above its best for
    ``CREEP_STALL_RAMPS`` × ``ramp_s`` (a plateau), or after ``CREEP_RAMP_CAP`` × ``ramp_s`` in
    all, the ramp stops and returns the hold values: the least sticky μ_s of the last
    ``ramp_s``, ``CREEP_HOLD_MARGIN`` of the range stickier (the slab then comes to rest, and the lines' cohesion takes up the rest
    once they are cemented: the slab was cemented at rest at the lowest friction it stood on).
    A stall is also what too few Gauss–Seidel sweeps per step give: the under-solved slab
    creeps at any friction (medium.yaml at two sweeps a step stalls at μ_SR 0.330, at 40 it
    does not stall; ``solver.min_sweeps``, docs/engine.md "Sweeps in quasi-static packings").
    """
    from slidesim.interactions import Interaction

    table = sim.table
    start = {}
    for (line, domain), inter in original.items():
        res = sim.line_resultant(line)
        demand = abs(res.tangential) / res.normal if res.normal > 0 else inter.mu_s
        start[(line, domain)] = min(table.get(line, domain).mu_s, max(demand, inter.mu_s))
    n_full = max(1, int(math.ceil(ramp_s / sim.dt - 1e-9)))
    f = 0.0        # 0: start values, 1: the lines' own
    recent = np.zeros(n_full)      # f over the last n_full steps (a ring)
    progress = RampProgress(n_full)
    peak = 0.0
    steps = 0
    t0 = time.perf_counter()
    try:
        while f < 1.0:
            speed = float(np.mean(np.linalg.norm(sim.disks.v, axis=1)))
            f = min(1.0, f + 1.0 / n_full) if speed < creep_speed else max(0.0, f - 1.0 / n_full)
            recent[steps % n_full] = f
            for key, inter in original.items():
                mu = start[key] + f * (inter.mu_s - start[key])
                table.set(*key, Interaction(**{**inter.__dict__, "mu_s": mu}))
            stats = sim.step()
            steps += 1
            peak = max(peak, stats.kinetic_energy)
            stalled = progress.stalled(f)
            if steps % 50 == 0 or f >= 1.0 or stalled:
                notify("relax", {"stage": "ramp", "t": sim.t, "steps": steps,
                                 "kinetic_energy": stats.kinetic_energy, "ke_ratio": f,
                                 "max_velocity": stats.max_velocity, "sweeps": stats.sweeps,
                                 "quiet_s": 0.0, "wall_s": time.perf_counter() - t0})
            if stalled:
                hold = max(0.0, float(recent.min()) - CREEP_HOLD_MARGIN)
                return peak, {key: start[key] + hold * (inter.mu_s - start[key])
                              for key, inter in original.items()}
    finally:
        _restore(sim, original)
    return peak, {}


def _relax_creep(sim, criterion, equilibrate, progress, raise_if_not_reached, pre_settle_s,
                 settle_line_mu_s, ramp_s, creep_speed, cement_lines=None):
    from slidesim.interactions import Interaction

    notify = progress or (lambda stage, info: None)
    if pre_settle_s > 0:
        pre = RelaxationCriterion(criterion.max_velocity, criterion.kinetic_energy_ratio,
                                  pre_settle_s, criterion.window)
        raised = _stick_lines(sim, settle_line_mu_s) if settle_line_mu_s else {}
        try:
            with warnings.catch_warnings():   # a fixed duration, not a relaxation: no warning
                warnings.simplefilter("ignore", RelaxationWarning)
                relax(sim, pre, measure_solid_fraction=False,
                      progress=lambda info: notify("relax", {"stage": "pre_settle", **info}))
        except BaseException:
            _restore(sim, raised)
            raise
    else:
        raised = {}
    pre_time = sim.t
    created = _create_bonds_of(sim, "disk_disk")
    notify("bonds", {"n_bonds": created, "by_kind": bond_counts(sim), "stage": "slab"})
    before = sim.bonds.n
    ramp_peak, hold = (_ramp_line_friction(sim, raised, ramp_s, notify, creep_speed)
                       if raised else (0.0, {}))
    for key, mu in hold.items():          # stalled: rest at the hold friction
        sim.table.set(*key, Interaction(**{**raised[key].__dict__, "mu_s": mu}))
    try:
        settle = relax(sim, criterion, reference_peak=ramp_peak,
                       progress=lambda info: notify("relax", {"stage": "creep", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken = before - sim.bonds.n
        mobilisation = {"settle": line_mobilisation(sim)}
        n_line = _create_bonds_of(sim, "disk_line", cement_lines)
    finally:
        _restore(sim, {key: raised[key] for key in hold})
    cemented_at = {}
    for (line, _), mu in hold.items():
        cemented_at[line] = max(cemented_at.get(line, 0.0), float(mu))
    created += n_line
    created_by_kind = bond_counts(sim)
    created_by_kind["disk_disk"] += broken      # created, whether intact now or not
    notify("bonds", {"n_bonds": n_line, "by_kind": bond_counts(sim), "stage": "lines"})
    report = None
    if equilibrate:
        before = sim.bonds.n
        report = relax(sim, criterion, reference_peak=settle.peak_kinetic_energy_j,
                       progress=lambda info: notify("relax", {"stage": "equilibrate", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken += before - sim.bonds.n
        mobilisation["equilibrate"] = line_mobilisation(sim)
    return SlopeRelaxation(settle, report, created, broken, {}, created_by_kind,
                           bond_counts(sim), "creep", float(pre_time), mobilisation, cemented_at)


def _relax_slope(sim, criterion, settle_line_mu_s, equilibrate, progress, raise_if_not_reached):
    from slidesim.interactions import Interaction

    notify = progress or (lambda stage, info: None)
    table = sim.table
    original = {}
    raised: dict[str, float] = {}
    domains = _domains(table)
    for line in sim.lines.names:
        for domain in domains:
            inter = table.get(line, domain)
            if inter.sigma_a > 0 and inter.mu_s < settle_line_mu_s:
                original[(line, domain)] = inter
                table.set(line, domain, Interaction(**{**inter.__dict__, "mu_s": settle_line_mu_s}))
                raised[line] = settle_line_mu_s
    try:
        settle = relax(sim, criterion,
                       progress=lambda info: notify("relax", {"stage": "settle", **info}),
                       raise_if_not_reached=raise_if_not_reached)
    finally:
        for (line, domain), inter in original.items():
            table.set(line, domain, inter)
    mobilisation = {"settle": line_mobilisation(sim)}
    created = create_bonds_warm(sim)
    created_by_kind = bond_counts(sim)
    notify("bonds", {"n_bonds": created, "by_kind": created_by_kind})
    report = None
    broken = 0
    if equilibrate:
        before = sim.bonds.n
        report = relax(sim, criterion,
                       progress=lambda info: notify("relax", {"stage": "equilibrate", **info}),
                       raise_if_not_reached=raise_if_not_reached)
        broken = before - sim.bonds.n
        mobilisation["equilibrate"] = line_mobilisation(sim)
    return SlopeRelaxation(settle, report, created, broken, raised, created_by_kind,
                           bond_counts(sim), "settle_then_bond", 0.0, mobilisation)
