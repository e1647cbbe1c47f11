"""The relaxation criterion and the reports of a relaxation: :class:`RelaxationReport` (one
stage of a slope's preparation, or a laboratory sample's relaxation, the criterion named) and
:class:`SlopeRelaxation` (the stages of a slope's preparation)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from slidesim.errors import RelaxationFailedError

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


SLOPE = "slope"
"""The criterion of a slope's preparation, :class:`RelaxationCriterion`: every disk slower than
its ``max_velocity`` and the kinetic energy below its ``kinetic_energy_ratio`` × the peak."""
SAMPLE = "sample"
"""The static criterion of a laboratory sample (``labtests.sample.make_sample``): the wall
loads balance the confining pressure, the solid fraction no longer drifts and the kinetic
energy per disk is below a fraction of p⟨d⟩² (docs/labtests.md, "Sample preparation")."""

# the keys of RelaxationReport.as_dict under each criterion, in order: key → attribute
_KEYS = {
    SLOPE: {key: key for key in (
        "reached", "reason", "time_s", "steps", "wall_time_s", "kinetic_energy_j",
        "peak_kinetic_energy_j", "kinetic_energy_ratio", "ke_per_weight_diameter",
        "max_velocity_m_s", "solid_fraction", "coordination", "max_overlap_m",
        "nonconverged_steps", "mean_sweeps", "n_disks", "criterion")},
    SAMPLE: {"reached": "reached", "damped_time_s": "damped_time_s", "window_s": "window_s",
             "total_time_s": "time_s", "wall_balance": "wall_balance",
             "solid_fraction_drift": "solid_fraction_drift",
             "kinetic_energy_ratio": "kinetic_energy_ratio", "coordination": "coordination",
             "coordination_nonrattler": "coordination_nonrattler",
             "rattler_fraction": "rattler_fraction", "n_steps": "steps",
             "nonconverged_steps": "nonconverged_steps", "wall_time_s": "wall_time_s",
             "criterion": "criterion"},
}


@dataclass
class RelaxationReport:
    """What a relaxation reached, under the criterion ``criterion_name`` names: :data:`SLOPE`
    (a slope's preparation, :func:`relax`) or :data:`SAMPLE` (a laboratory sample).

    Under both: reached (the criterion held over its window before the time cap; False is
    reported, never silent); time_s: simulated time of the relaxation (s); steps;
    wall_time_s; kinetic_energy_ratio — slope: final KE / its peak, sample: the largest KE per
    disk over the window in units of p⟨d⟩² (the work of the confining load over one
    diameter); coordination: mean number of load-bearing contacts per disk (disk–disk counted
    at both disks, disk–line once; Z), a sample's averaged over the window;
    nonconverged_steps of the Gauss–Seidel solver; criterion: the thresholds used (dict).

    Slope only (None for a sample): reason, one line saying why it stopped;
    kinetic_energy_j and peak_kinetic_energy_j (J, per metre of slice);
    ke_per_weight_diameter: KE / (W ⟨d⟩) (dimensionless); max_velocity_m_s; solid_fraction:
    disk area / area of the packing (its closed outline, see :func:`packing_solid_fraction`);
    max_overlap_m; mean_sweeps per step; n_disks.

    Sample only (None for a slope): damped_time_s, the damped compaction before the plain
    NSCD (s); window_s, over which the static criterion held (s); wall_balance, the largest
    |F_contact/F_applied − 1| of the walls over the window; solid_fraction_drift, the range of
    the solid fraction over the window; coordination_nonrattler, Z of the disks left after
    iteratively removing those with fewer than 3 force-bearing contacts (rattlers: a
    frictionless disk needs 3 to be held); rattler_fraction, the fraction removed.

    :meth:`as_dict` gives the keys of its criterion only (a sample's simulated time and steps
    under their names there, ``total_time_s`` and ``n_steps``).
    """

    reached: bool
    time_s: float
    steps: int
    wall_time_s: float
    kinetic_energy_ratio: float
    coordination: float
    nonconverged_steps: int
    criterion: dict = field(default_factory=dict)
    criterion_name: str = SLOPE
    reason: str | None = None
    kinetic_energy_j: float | None = None
    peak_kinetic_energy_j: float | None = None
    ke_per_weight_diameter: float | None = None
    max_velocity_m_s: float | None = None
    solid_fraction: float | None = None
    max_overlap_m: float | None = None
    mean_sweeps: float | None = None
    n_disks: int | None = None
    damped_time_s: float | None = None
    window_s: float | None = None
    wall_balance: float | None = None
    solid_fraction_drift: float | None = None
    coordination_nonrattler: float | None = None
    rattler_fraction: float | None = None

    def __post_init__(self):
        if self.criterion_name not in _KEYS:
            raise ValueError(f"RelaxationReport.criterion_name = {self.criterion_name!r}: "
                             f"choose from {', '.join(_KEYS)}")
        missing = [attr for attr in _KEYS[self.criterion_name].values()
                   if getattr(self, attr) is None]
        if missing:
            raise ValueError(f"RelaxationReport under the {self.criterion_name} criterion "
                             f"needs {', '.join(missing)}")

    def as_dict(self) -> dict:
        return {key: dict(self.criterion) if attr == "criterion" else getattr(self, attr)
                for key, attr in _KEYS[self.criterion_name].items()}

    @classmethod
    def from_dict(cls, d: dict, criterion_name: str = SLOPE) -> "RelaxationReport":
        """The report :meth:`as_dict` gave ``d`` under ``criterion_name``."""
        keys = _KEYS[criterion_name]
        unknown = [key for key in d if key not in keys]
        if unknown:
            raise ValueError(f"not a {criterion_name} relaxation report: unknown keys "
                             f"{', '.join(unknown)}")
        return cls(criterion_name=criterion_name, **{keys[key]: value for key, value in d.items()})

    def summary(self) -> str:
        state = "relaxed" if self.reached else "NOT RELAXED"
        if self.criterion_name == SAMPLE:
            return (f"{state}: t = {self.time_s:.3g} s in {self.steps} steps "
                    f"({self.wall_time_s:.1f} s wall), wall balance {self.wall_balance:.3g}, "
                    f"ν drift {self.solid_fraction_drift:.2g}, KE/(p<d>²) per disk "
                    f"{self.kinetic_energy_ratio:.2g}, Z = {self.coordination:.2f} "
                    f"(non-rattlers {self.coordination_nonrattler:.2f})")
        return (f"{state}: {self.reason}; t = {self.time_s:.3g} s in {self.steps} steps "
                f"({self.wall_time_s:.1f} s wall), KE = {self.kinetic_energy_j:.3g} J "
                f"({self.kinetic_energy_ratio:.2g} of peak, KE/(W<d>) = "
                f"{self.ke_per_weight_diameter:.2g}), max v = {self.max_velocity_m_s:.3g} m/s, "
                f"ν = {self.solid_fraction:.3f}, Z = {self.coordination:.2f}")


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
