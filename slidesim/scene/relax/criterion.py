"""The relaxation criterion and the reports of a relaxation: :class:`RelaxationReport` (one
stage) and :class:`SlopeRelaxation` (the stages of a slope's preparation)."""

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
