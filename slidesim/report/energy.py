"""The energy budget of a run (``energy_balance`` in summary.json) from the per-step ledger of
:func:`slidesim.step.energy`."""

from __future__ import annotations

import numpy as np


def energy_balance(data: dict[str, np.ndarray]) -> dict[str, float] | None:
    """The run's energy budget from the per-step ledger (:func:`slidesim.step.energy`).

    KE_end − KE_start = W_gravity + W_other loads + W_contacts, step by step exactly (θ = 1/2:
    W_gravity = Σ m g · Δx). dissipated_j = −Σ W_contacts (friction, inelastic collisions,
    broken bonds); created_j = Σ of the steps' positive W_contacts, energy the solver put in
    (push out of overlaps, unconverged sweeps), as a fraction of W_gravity in created_fraction;
    closure_relative = |ΔKE − ΣW| / W_gravity (rounding, and the kinetic energy of disks
    removed between steps by erosion). KE_start: the kinetic energy before the first recorded
    step, KE₁ − W₁.
    """
    if not len(data["series/time"]):
        return None
    wg = float(np.sum(data["series/work_gravity"]))
    wl = float(np.sum(data["series/work_loads"]))
    wc = np.asarray(data["series/work_contacts"], float)
    ke = np.asarray(data["series/kinetic_energy"], float)
    ke_start = max(0.0, float(ke[0] - data["series/work_loads"][0] - wc[0]))
    ke_end = float(ke[-1])
    scale = abs(wg) if wg != 0 else max(abs(wl), 1.0)
    created = float(wc[wc > 0].sum())
    return {"gravity_work_j": wg, "other_loads_work_j": wl - wg,
            "dissipated_j": -float(wc.sum()), "created_j": created,
            "created_fraction": created / scale,
            "kinetic_energy_start_j": ke_start, "kinetic_energy_end_j": ke_end,
            "kinetic_energy_peak_j": float(np.max(data["series/kinetic_energy"])),
            "closure_relative": abs(ke_end - ke_start - wl - float(wc.sum())) / scale}
