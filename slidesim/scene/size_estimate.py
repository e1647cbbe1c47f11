"""How big a case is before anything is built: disks, memory, and a rough compute time.

``slidesim check`` prints the estimate; :func:`size_problem` refuses a case above
``run.max_disks`` or whose state would not fit in this machine's memory, before any work starts
(a 2·10⁷-disk section otherwise dies allocating, minutes later).

The figures are estimates from measured constants (each documented below); they are meant to
tell 10⁴ from 10⁷ disks, not to plan a schedule.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass

SOLID_FRACTION = 0.82
"""Disk area over domain area after deposition, the upper end of what the preparation reports
(docs/preparation.md: ν = 0.71–0.82), so the disk count errs high."""

BYTES_PER_DISK = 2048
"""Simulation state, contacts and detection cells per disk (B): 650–840 B measured on settled
piles of 4 000 and 16 000 disks (resident memory after three steps), with a margin of 2.5× for
the preparation's temporaries."""

BYTES_PER_DISK_FRAME = 140
"""Recorded output per disk and frame (B): position, rotation, velocity, spin, displacement,
flags (66 B) and about two contacts a disk (2 × 33 B), kept in memory until result.h5 is
written."""

SECONDS_PER_DISK_STEP = 9.4e-6
"""Wall time per disk and step on a 2-core laptop (s): the bundled quick case, 1 953 disks,
30 117 steps in 553 s at about 80 sweeps a step (docs/jiufengershan.md). Larger piles need more
sweeps a step, so this is a lower bound for them."""


@dataclass(frozen=True)
class SizeEstimate:
    n_disks: int
    """Expected number of disks (rounded up)."""
    memory_bytes: int
    """Simulation state without recorded frames (B)."""
    memory_per_frame_bytes: int
    """Added per output frame (B)."""
    frames: int | None
    """Output frames of the run (run.duration_s / run.output_interval_s); None when the run
    ends on its stop criterion only."""
    wall_s_per_simulated_s: float
    """Rough compute time per simulated second of the run (s), preparation excluded."""

    def as_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        mem = self.memory_bytes + (self.frames or 0) * self.memory_per_frame_bytes
        frames = (f"{self.frames} frames" if self.frames is not None
                  else f"+{_mb(self.memory_per_frame_bytes)} per frame")
        return (f"~{self.n_disks:,} disks, ~{_mb(mem)} of memory ({frames}), roughly "
                f"{_duration(self.wall_s_per_simulated_s)} of compute per simulated second")


def _mb(n: float) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def _duration(s: float) -> str:
    return f"{s:.2g} s" if s < 120 else f"{s / 60:.2g} min" if s < 7200 else f"{s / 3600:.2g} h"


def estimate(case, section) -> SizeEstimate:
    """The size of a validated case whose cross-section ``section`` is loaded (its domains'
    areas, m²)."""
    from slidesim.scene.sizes import size_distributions

    dists = size_distributions(case)
    n = 0.0
    for dom in section.domains:
        n += SOLID_FRACTION * dom.polygon.area / dists[dom.name].mean_area_by_number()
    n_disks = int(math.ceil(n))
    run = case.run
    frames = None if run.duration_s is None else int(math.ceil(run.duration_s / run.output_interval_s)) + 1
    return SizeEstimate(
        n_disks=n_disks,
        memory_bytes=n_disks * BYTES_PER_DISK,
        memory_per_frame_bytes=n_disks * BYTES_PER_DISK_FRAME,
        frames=frames,
        wall_s_per_simulated_s=n_disks * SECONDS_PER_DISK_STEP / case.solver.dt_s,
    )


def physical_memory_bytes() -> int | None:
    """This machine's physical memory (B), or None where the OS does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def size_problem(case, est: SizeEstimate) -> tuple[str, str, str] | None:
    """(field path, message, fix) when the case is too big to start, else None."""
    limit = case.run.max_disks
    if est.n_disks > limit:
        return ("run.max_disks",
                f"the section holds about {est.n_disks:,} disks, above run.max_disks = {limit:,} "
                f"({est.summary()})",
                "use larger grains (materials.*.grains) or a smaller section; or, if this size "
                f"is intended, set run.max_disks: {10 ** math.ceil(math.log10(est.n_disks)):,}")
    ram = physical_memory_bytes()
    need = est.memory_bytes + (est.frames or 0) * est.memory_per_frame_bytes
    if ram is not None and need > 0.8 * ram:
        return ("run",
                f"the run needs about {_mb(need)} of memory, more than 80 % of this machine's "
                f"{_mb(ram)} ({est.summary()})",
                "use larger grains, a smaller section, or fewer frames "
                "(a larger run.output_interval_s)")
    return None
