"""Plain relaxation under gravity (:func:`relax`) and the measures of a packing it reports."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict
from typing import Callable

import numpy as np

from slidesim.analysis.networks import coordination_number
from slidesim.loads.base import GRAVITY_M_S2
from slidesim.scene.relax.criterion import (MIN_WINDOW_STEPS, RelaxationCriterion,
                                            RelaxationNotReachedError, RelaxationReport,
                                            RelaxationWarning)
from slidesim.state import DISK_DISK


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
