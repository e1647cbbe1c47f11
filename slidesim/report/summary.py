"""summary.json of a landslide run: :func:`build_summary` computes its keys
(:data:`slidesim.report.summary_keys.SUMMARY_KEYS`) from the result datasets."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from slidesim.io.finite_json import finite
from slidesim.report.energy import energy_balance
from slidesim.report.phases import phase_times
from slidesim.report.static_phase import static_phase_check

if TYPE_CHECKING:
    from slidesim.run import RunScene


def build_summary(scene: RunScene, data: dict[str, np.ndarray], status: str, wall: float,
                  steps_done: int) -> dict:
    """summary.json content (keys in :data:`SUMMARY_KEYS`) from the result datasets."""
    from slidesim.analysis.runout import runout
    from slidesim.report.le_comparison import le_comparison  # shapely, scipy: when run

    sim = scene.sim
    t = data["series/time"]
    vmax, vmean = data["series/max_velocity"], data["series/mean_velocity"]
    level = data["series/water_level"]
    phases = phase_times(t, vmean, sim.dt) if len(t) else {}
    t_fail = phases.get("triggering")
    h_c = None
    if t_fail is not None and scene.water is not None:
        h_c = float(level[np.searchsorted(t, t_fail)])
    pos = data["frames/position"]
    ro = runout(pos[0], pos[-1], data["disks/radius"], data["disks/mass"])
    final_lines = {}
    for name in scene.lines:
        final_lines[name] = {k + "_n": float(np.mean(data[f"series/lines/{name}/{k}"][-10:]))
                             if len(t) else 0.0
                             for k in ("normal_effective", "tangential", "pore_pressure")}
    mu_sr = next((scene.line_friction.get(n) for n, (role, _) in scene.lines.items()
                  if role == "rupture_surface"), None)
    k = int(np.argmax(vmax)) if len(vmax) else 0
    return finite({
        "status": status,
        "error": None,
        "outputs_error": None,
        "preparation_relaxed": scene.preparation.get("relaxed"),
        "n_disks": int(len(data["disks/radius"])),
        "n_steps": int(steps_done),
        "sim_time_s": float(t[-1]) if len(t) else 0.0,
        "wall_time_s": wall,
        "wall_time_preparation_s": scene.preparation.get("wall_time_s", 0.0),
        "prepared_from_cache": scene.preparation.get("from_cache"),
        "critical_water_height_m": h_c,
        "critical_time_s": t_fail,
        "critical_water_height_le_m": scene.le_critical_height_m,
        "phases": phases,
        "runout_front_m": ro.front_travel_m,
        "runout_com_m": ro.com_travel_x_m,
        "runout": ro.as_dict(),
        "max_velocity_mps": float(vmax[k]) if len(vmax) else 0.0,
        "max_velocity_time_s": float(t[k]) if len(t) else None,
        "max_mean_velocity_mps": float(vmean.max()) if len(vmean) else 0.0,
        "max_overlap_m": float(data["series/max_overlap"].max()) if len(t) else 0.0,
        "nonconverged_steps": int(np.count_nonzero(~data["series/converged"].astype(bool))),
        "mean_sweeps": float(data["series/sweeps"].mean()) if len(t) else 0.0,
        "final_water_level_m": float(level[-1]) if len(level) else 0.0,
        "final_line_resultants": final_lines,
        "case": scene.case_path or None,
        "cache_key": scene.preparation.get("cache_key"),
        "preparation_report": scene.preparation.get("report"),
        "limit_equilibrium_error": scene.preparation.get("le_error"),
        "static_phase": (static_phase_check(data, scene.lines, mu_sr, phases, sim.dt)
                         if scene.water is not None else None),
        "energy_balance": energy_balance(data),
        "limit_equilibrium": le_comparison(scene, data, phases, sim.dt),
    })
