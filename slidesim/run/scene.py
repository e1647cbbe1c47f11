"""What a run runs and what it gives: :class:`RunSettings` (when to write, when to stop),
:class:`RunScene` (the prepared simulation and what the outputs need) and :class:`RunResult`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from slidesim.errors import InputError
from slidesim.loads.triggers import output_mask_names


@dataclass
class RunSettings:
    """When to write and when to stop (from the case's ``run`` section)."""

    duration_s: float | None = None
    stop_kinetic_energy_j: float | None = None
    stop_max_velocity_m_s: float | None = None
    output_interval_s: float = 1.0
    trigger_end_s: float = 0.0
    checkpoint_every: int = 2000

    def __post_init__(self):
        if self.duration_s is None and self.stop_kinetic_energy_j is None \
                and self.stop_max_velocity_m_s is None:
            raise InputError("run: no end (give run.duration_s and/or run.stop)")


@dataclass
class RunScene:
    """A prepared simulation and what the outputs need to describe it.

    sim: the relaxed, bonded Simulation with its loads (the triggers) installed and its reference
    marked; water: the water-table load or None (needs ``level(t)`` and ``geometry``: the
    recorded water level and surface); pore_pressure: ``(sim, name) → U`` N, the pore-pressure
    resultant on a line, or None (0); the effective normal and tangential resultants are the
    contact resultants (``sim.line_resultant``); masks: callables ``sim → {mask name: (n,)
    bool}``, the sources of the per-disk output masks
    (:func:`slidesim.loads.triggers.output_masks`; a case's scene: its triggers'
    :meth:`~slidesim.loads.base.Trigger.output_masks` and its line strengths' weakened disks);
    lines: name → (role, (k, 2) points); domain_names: names of the disk groups in order.
    """

    sim: Any
    settings: RunSettings
    lines: dict[str, tuple[str, np.ndarray]]
    domain_names: list[str]
    water: Any = None
    pore_pressure: Callable | None = None
    case_text: str = ""
    case_path: str = ""
    le_critical_height_m: float | None = None
    le_inputs: tuple | None = None    # (SlabGeometry, Strengths, DEM solid fraction)
    hooks: list = field(default_factory=list)
    masks: list[Callable] = field(default_factory=list)
    line_friction: dict[str, float] = field(default_factory=dict)
    preparation: dict[str, Any] = field(default_factory=dict)
    rebuild_id: str = ""
    case_identity: str = ""

    def identity(self) -> dict[str, str]:
        """What a checkpoint of this scene must match to be resumed: the prepared scene
        (``rebuild_id``) and the case's content (:func:`case_identity`)."""
        return {"scene": self.rebuild_id, "case": self.case_identity}

    def output_masks(self) -> dict[str, np.ndarray]:
        """(n,) bool for each registered output mask
        (:func:`~slidesim.loads.triggers.output_masks`), the current disks: what the sources
        in ``masks`` give, OR-ed by name (False where none names it)."""
        n = self.sim.disks.n
        names = output_mask_names()
        out = {name: np.zeros(n, bool) for name in names}
        for source in self.masks:
            for name, mask in source(self.sim).items():
                if name not in out:
                    raise KeyError(f"output mask {name!r} is not registered {names}: declare it "
                                   "in its trigger's masks (slidesim.loads.base.OutputMask)")
                out[name] |= np.asarray(mask, bool)
        return out

    def water_level(self) -> float:
        """Height of the water table now, m (0 without one)."""
        if self.water is None:
            return 0.0
        return float(max(0.0, self.water.level(self.sim.t)))


@dataclass
class RunResult:
    """What a run produced: paths, the summary dict and how it ended."""

    out_dir: Path
    result_path: Path
    summary: dict
    status: str
    figures: list[Path] = field(default_factory=list)
    vtk_path: Path | None = None
