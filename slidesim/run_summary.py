"""summary.json of a landslide run: its keys, the definitions behind them (phases, critical
water height, static-phase checks, energy balance) and :func:`build_summary`, which computes
them from the result datasets. ``docs/outputs.md`` renders :data:`SUMMARY_KEYS` and
:data:`CRITERIA_DOC` after the layout of result.h5 (:func:`outputs_markdown`;
``python -m slidesim.run_summary > docs/outputs.md``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from slidesim.io.finite_json import finite

if TYPE_CHECKING:
    from slidesim.run import RunScene

DESTABILISATION_SPEED_M_S = 0.01
"""Mean disk speed that ends the static phase (start of destabilisation), m/s."""
FAILURE_SPEED_M_S = 0.1
"""Mean disk speed that defines failure (the critical water height), m/s."""
PROPAGATION_SPEED_M_S = 1.0
"""Mean disk speed that starts the propagation phase (the avalanche), m/s."""
SMOOTHING_S = 1.0
"""Window of the moving average applied to the mean speed before the thresholds, s."""

CRITERIA_DOC = f"""
## Definitions

**End of a run.** After every step, and only once every trigger has finished (the water table
has reached its final height, the accelerogram has ended, the erosion window has left its
line), the run stops at *equilibrium* when the total kinetic energy is below
`run.stop.kinetic_energy_j` **and** every disk is slower than `run.stop.max_velocity_m_s` (each
only where given). It always stops at `run.duration_s` (status *duration*), and at `--until T`
(status *until*: a deliberate interruption; `--resume` continues). Times are counted from the
relaxed state.

**Phases** (thesis fig. 5.11), from the mean disk speed v̄ (trailing average over
{SMOOTHING_S:g} s): *propagation* starts when v̄ first exceeds {PROPAGATION_SPEED_M_S:g} m/s;
*triggering* (failure) where v̄ last rose above {FAILURE_SPEED_M_S:g} m/s before that;
*destabilisation* where v̄ last rose above {DESTABILISATION_SPEED_M_S:g} m/s before failure;
*static* before. Excursions that die out (a settling transient at the trigger start,
stick-slip events during the rise) therefore stay in the static phase. Without propagation,
failure is the first rise above {FAILURE_SPEED_M_S:g} m/s that lasts to the end of the run.

**Critical water height** `critical_water_height_m`: the water table height at failure (the
start of the triggering phase); null if the slope never failed. `critical_water_height_le_m` is the limit-equilibrium estimate of the
same section (`slidesim.limit_equilibrium.critical_water_height`).

**Static-phase checks** (`static_phase`): over the static phase (from the first quiet moment
after the rise began, v̄ < {DESTABILISATION_SPEED_M_S:g} m/s, to 90 % of the time to destabilisation, end values averaged over {SMOOTHING_S:g} s): the changes
ΔT_SR, ΔN'_SR of the rupture surface's tangential and effective normal resultants, the ratio
ΔT_SR / (μ_SR ΔN'_SR) (thesis: ≈ 1), and the along-dip balance: the change of the buttress
resultant projected on the down-dip direction of SR against −ΔT_SR (ratio ≈ 1).
ΔT = μ ΔN' holds for the contacts at their Coulomb bound, so the check also reports SR's
mobilisation T_SR/(μ_SR N'_SR) over the window (`mobilisation_start/min/max`, smoothed), the
water level from which it stays at the limit (≥ 0.99, `mobilised_from_water_level_m`) and the
least-squares slope dT_SR/dN'_SR over μ_SR from there on
(`ratio_slope_dT_dN_over_mu_mobilised`, ≈ 1).

**Energy balance** (`energy_balance`, SPEC §6 gate): every step, KE⁺ − KE⁻ = W_loads +
W_contacts exactly (`slidesim.step.energy`; θ = 1/2, so gravity's work is Σ m g · Δx).
Summed over the run: `gravity_work_j` (the potential energy released), `other_loads_work_j`
(buoyancy, seismic), `dissipated_j` = −Σ W_contacts, `created_j` = Σ of the positive step
values of W_contacts (energy the solver put in: overlap push-out, unconverged sweeps) and
`created_fraction` = created / gravity work, kinetic energy at the start, end and peak, and
`closure_relative` = |ΔKE − ΣW| / gravity work.

**Runout**: see `slidesim.analysis.runout` (front = 99 % quantile of the leading edges x + r;
centre of mass travel along x).
"""

SUMMARY_KEYS: tuple[tuple[str, str, str], ...] = (
    ("status", "", "how the run ended: equilibrium, duration, until or diverged; with the "
     "suffix _unrelaxed (e.g. equilibrium_unrelaxed) when the preparation missed its relaxation "
     "criterion and the case allows it (run.preparation.relaxation.allow_unrelaxed)"),
    ("error", "", "the solver's diagnosis when status is diverged, else null"),
    ("outputs_error", "", "why a diverged run's figures or VTK series could not be made, else "
     "null"),
    ("preparation_relaxed", "", "whether the preparation reached its relaxation criterion; "
     "null for a scene not prepared from a case"),
    ("n_disks", "1", "disks at the start of the run"),
    ("n_steps", "1", "time steps after the relaxed state"),
    ("sim_time_s", "s", "simulated time after the relaxed state"),
    ("wall_time_s", "s", "wall-clock time of the simulation (all resumed parts together)"),
    ("wall_time_preparation_s", "s", "wall-clock time of the preparation (≈ 0 from the cache)"),
    ("prepared_from_cache", "", "whether the relaxed scene came from the cache"),
    ("critical_water_height_m", "m", "DEM water height at failure (definition above); null if "
     "the slope never failed"),
    ("critical_time_s", "s", "time of failure; null if never"),
    ("critical_water_height_le_m", "m", "limit-equilibrium critical water height of the section; "
     "null if not available"),
    ("phases", "s", "start time of each phase (static, destabilisation, triggering, "
     "propagation); null where not reached"),
    ("runout_front_m", "m", "front travel along x"),
    ("runout_com_m", "m", "centre-of-mass travel along x"),
    ("runout", "m", "front and centre-of-mass positions and travels"),
    ("max_velocity_mps", "m/s", "largest disk speed of the run"),
    ("max_velocity_time_s", "s", "when it occurred"),
    ("max_mean_velocity_mps", "m/s", "largest mean disk speed"),
    ("max_overlap_m", "m", "largest overlap of the run"),
    ("nonconverged_steps", "1", "steps where Gauss–Seidel reached max_sweeps"),
    ("mean_sweeps", "1", "mean Gauss–Seidel sweeps per step"),
    ("final_water_level_m", "m", "water table height at the end"),
    ("final_line_resultants", "N", "per line: normal_effective, tangential, pore_pressure at the "
     "end (averaged over the last 10 steps)"),
    ("static_phase", "N", "static-phase force balance (definition above)"),
    ("energy_balance", "J", "energy budget of the run: work of gravity and of the other loads "
     "(buoyancy, seismic), energy dissipated and created by the contacts, kinetic energy, and "
     "the closure error (definition above)"),
    ("case", "", "path of the case file"),
    ("cache_key", "", "cache key of the relaxed scene"),
    ("preparation_report", "", "the preparation's report (deposition, relaxation)"),
    ("limit_equilibrium_error", "", "why the limit-equilibrium estimate is missing, or null"),
    ("limit_equilibrium", "m, N", "the limit-equilibrium estimate beside the DEM: critical "
     "heights from the case, with the DEM's solid fraction, and with the DEM's toe capacity "
     "(slidesim.limit_equilibrium.dem_comparison); null without a water table"),
    ("result_file", "", "path of result.h5"),
    ("figures", "", "paths of the figures"),
    ("vtk", "", "path of the .pvd file, or null"),
)
"""Keys of summary.json: (key, units, meaning)."""


# ------------------------------------------------------------------------------------ outputs
def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or len(y) < 2:
        return np.asarray(y, float)
    kernel = np.ones(n) / n
    pad = np.concatenate([np.full(n - 1, y[0]), y])
    return np.convolve(pad, kernel, mode="valid")


def _uniform(t: np.ndarray) -> bool:
    """Whether the samples are evenly spaced (a fixed Δt; an adaptive one is not)."""
    d = np.diff(np.asarray(t, float))
    return len(d) == 0 or bool(np.allclose(d, d[0], rtol=1e-6, atol=0.0))


def _smooth(t: np.ndarray, y: np.ndarray, window_s: float, dt: float) -> np.ndarray:
    """Trailing mean of ``y`` over ``window_s`` seconds: over round(window_s/dt) samples when
    the steps are even (a fixed Δt), over the samples of (t − window_s, t] otherwise, the
    first sample standing in for the times before the start, as with even steps."""
    y = np.asarray(y, float)
    if _uniform(t):
        return _moving_average(y, max(1, int(round(window_s / dt))))
    t = np.asarray(t, float)
    csum = np.concatenate([[0.0], np.cumsum(y)])
    start = np.searchsorted(t, t - window_s, side="right")
    count = np.arange(1, len(t) + 1) - start
    mean = (csum[1:] - csum[start]) / np.maximum(count, 1)
    # before the first sample: y[0] stands in for the part of the window before t[0]
    w_pad = np.clip(t[0] - (t - window_s), 0.0, None) / window_s
    return w_pad * y[0] + (1.0 - w_pad) * mean


def _window(t: np.ndarray, i: int, window_s: float, dt: float, forward: bool) -> slice:
    """The samples of the ``window_s`` after (``forward``) or up to sample ``i``."""
    if _uniform(t):
        w = max(1, int(round(window_s / dt)))
        return slice(i, min(len(t), i + w)) if forward else slice(max(0, i - w + 1), i + 1)
    if forward:
        return slice(i, max(i + 1, int(np.searchsorted(t, t[i] + window_s, side="left"))))
    return slice(min(i, int(np.searchsorted(t, t[i] - window_s, side="right"))), i + 1)


def _longer_than(t: np.ndarray, k: int, seconds: float, dt: float) -> bool:
    """Whether the samples from ``k`` on span more than ``seconds`` (counted in steps of
    ``dt`` when the steps are even)."""
    if _uniform(t):
        return len(t) - k > max(1, int(round(0.5 * seconds / dt))) * 2
    return float(t[-1] - t[k]) > seconds


def _last_rise_before(smooth: np.ndarray, threshold: float, end: int) -> int | None:
    """Index where ``smooth`` last rose above ``threshold`` before index ``end`` (it stays
    above from there to ``end``), or None if it is not above at ``end``."""
    if end < 0 or smooth[end] <= threshold:
        return None
    below = np.flatnonzero(smooth[:end + 1] <= threshold)
    return int(below[-1]) + 1 if len(below) else 0


def phase_times(time_s: np.ndarray, mean_velocity: np.ndarray, dt: float) -> dict[str, float | None]:
    """Start of the four phases of fig. 5.11 from the smoothed mean speed (see CRITERIA_DOC).

    Propagation starts when the smoothed mean speed v̄ first exceeds PROPAGATION_SPEED_M_S;
    triggering (failure) where v̄ last rose above FAILURE_SPEED_M_S before that, and
    destabilisation where it last rose above DESTABILISATION_SPEED_M_S before failure — so
    transients that die out (an initial settling, stick-slip events during the rise) do not
    count. Without propagation, failure is the first rise above FAILURE_SPEED_M_S that stays
    above it until the end of the run (a slide that keeps moving slowly).
    """
    time_s = np.asarray(time_s, float)
    out: dict[str, float | None] = {"static": float(time_s[0]) if len(time_s) else 0.0,
                                    "destabilisation": None, "triggering": None,
                                    "propagation": None}
    if len(time_s) == 0:
        return out
    smooth = _smooth(time_s, mean_velocity, SMOOTHING_S, dt)
    fast = np.flatnonzero(smooth > PROPAGATION_SPEED_M_S)
    if len(fast):
        i_prop = int(fast[0])
        out["propagation"] = float(time_s[i_prop])
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, i_prop)
    else:
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, len(smooth) - 1)
    if i_fail is None:
        return out
    out["triggering"] = float(time_s[i_fail])
    i_destab = _last_rise_before(smooth, DESTABILISATION_SPEED_M_S, i_fail)
    out["destabilisation"] = float(time_s[i_destab if i_destab is not None else i_fail])
    return out


def _down_dip(points: np.ndarray) -> np.ndarray:
    d = np.asarray(points[-1], float) - np.asarray(points[0], float)
    d = d / np.linalg.norm(d)
    return d if d[1] <= 0 else -d


def static_phase_check(data: dict[str, np.ndarray], lines: dict[str, tuple[str, np.ndarray]],
                       mu_sr: float | None, phases: dict, dt: float) -> dict | None:
    """ΔT_SR vs μ_SR ΔN'_SR and the along-dip balance over the static phase (CRITERIA_DOC)."""
    roles = {role: name for name, (role, _) in lines.items()}
    sr, bf = roles.get("rupture_surface"), roles.get("buttress")
    t = data["series/time"]
    level = data["series/water_level"]
    if sr is None or len(t) < 4:
        return None
    # start: the first quiet moment (smoothed mean speed below the destabilisation threshold)
    # once the rise has begun, so that a settling transient at the trigger start is skipped
    smooth = _smooth(t, data["series/mean_velocity"], SMOOTHING_S, dt)
    quiet = np.flatnonzero((smooth < DESTABILISATION_SPEED_M_S) & (level > 0))
    i0 = int(quiet[0]) if len(quiet) else 0
    end_t = phases.get("destabilisation") or phases.get("triggering") or float(t[-1])
    t_end = t[i0] + 0.9 * (end_t - t[i0])
    i1 = int(np.searchsorted(t, t_end))
    i1 = min(max(i1, i0 + 1), len(t) - 1)

    def avg(y, i, forward):
        sl = _window(t, i, SMOOTHING_S, dt, forward)
        return float(np.mean(y[sl], axis=0)) if np.ndim(y) == 1 else np.mean(y[sl], axis=0)

    T = data[f"series/lines/{sr}/tangential"]
    N = data[f"series/lines/{sr}/normal_effective"]
    U = data[f"series/lines/{sr}/pore_pressure"]
    dT, dN = avg(T, i1, False) - avg(T, i0, True), avg(N, i1, False) - avg(N, i0, True)
    out: dict[str, Any] = {
        "t_start_s": float(t[i0]), "t_end_s": float(t[i1]),
        "water_level_start_m": float(level[i0]), "water_level_end_m": float(level[i1]),
        "delta_T_SR_n": dT, "delta_N_eff_SR_n": dN,
        "delta_U_SR_n": avg(U, i1, False) - avg(U, i0, True), "mu_SR": mu_sr,
    }
    if mu_sr is not None and dN != 0:
        out["ratio_dT_over_mu_dN"] = dT / (mu_sr * dN)
    if mu_sr is not None:
        out.update(_sr_mobilisation(T, N, level, mu_sr, i0, i1, t, dt))
    if bf is not None:
        d = _down_dip(lines[sr][1])
        F = data[f"series/lines/{bf}/force"]
        dF = avg(F, i1, False) - avg(F, i0, True)
        dbf = float(np.dot(dF, d))
        out["delta_BF_down_dip_n"] = dbf
        out["delta_N_eff_BF_n"] = (avg(data[f"series/lines/{bf}/normal_effective"], i1, False)
                                   - avg(data[f"series/lines/{bf}/normal_effective"], i0, True))
        if dT != 0:
            out["ratio_dBF_over_minus_dT"] = dbf / (-dT)
        # every line's down-dip change: the weight's down-dip component is constant, so they sum to 0
        total = 0.0
        for name in lines:
            total += float(np.dot(avg(data[f"series/lines/{name}/force"], i1, False)
                                  - avg(data[f"series/lines/{name}/force"], i0, True), d))
        out["delta_all_lines_down_dip_n"] = total
    return out


MOBILISED = 0.99
"""SR counts as at its friction limit once T_SR / (μ_SR N'_SR) reaches this fraction."""


def _sr_mobilisation(T, N, level, mu_sr, i0, i1, t, dt) -> dict[str, Any]:
    """How much of SR's friction is used over the static window, T/(μ N') (smoothed), and the
    least-squares slope dT/dN' (over μ) once SR is at its limit: ΔT = μ ΔN' holds only for the
    contacts at their Coulomb bound, and a prepared slab may start with spare friction."""
    T = np.asarray(T[i0:i1 + 1], float)
    N = np.asarray(N[i0:i1 + 1], float)
    if len(T) < 2 or not np.all(N > 0):
        return {}
    t = np.asarray(t[i0:i1 + 1], float)
    used = _smooth(t, T / (mu_sr * N), SMOOTHING_S, dt)
    out: dict[str, Any] = {"mobilisation_start": float(used[0]),
                           "mobilisation_min": float(used.min()),
                           "mobilisation_max": float(used.max())}
    at_limit = np.flatnonzero(used >= MOBILISED)
    if len(at_limit) and _longer_than(t, int(at_limit[0]), 2 * SMOOTHING_S, dt):
        k = int(at_limit[0])
        slope = np.polyfit(N[k:], T[k:], 1)[0]
        out["mobilised_from_water_level_m"] = float(level[i0 + k])
        out["mobilisation_after_limit_min"] = float(used[k:].min())
        out["ratio_slope_dT_dN_over_mu_mobilised"] = float(slope / mu_sr)
    return out


def build_summary(scene: RunScene, data: dict[str, np.ndarray], status: str, wall: float,
                  steps_done: int) -> dict:
    """summary.json content (keys in :data:`SUMMARY_KEYS`) from the result datasets."""
    from slidesim.analysis.runout import runout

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
        "limit_equilibrium": _le_comparison(scene, data, phases, sim.dt),
    })


def _solid_fraction(sim, case) -> tuple[float, float]:
    """ν of the prepared slab: disk area over the area of the section's domains, and the
    packing's own (:func:`slidesim.scene.relax.packing_solid_fraction`)."""
    from slidesim.scene.relax import packing_solid_fraction

    area = sum(float(d.polygon.area) for d in case.cross_section.domains)
    filled = float(np.sum(np.pi * sim.disks.r ** 2) / area) if area > 0 else float("nan")
    return filled, packing_solid_fraction(sim.disks.x, sim.disks.r)


def _le_comparison(scene, data, phases, dt) -> dict | None:
    """:func:`slidesim.limit_equilibrium.dem_comparison` with the DEM's toe capacity: the
    largest down-dip buttress thrust (smoothed over SMOOTHING_S) before failure."""
    if scene.le_inputs is None:
        return None
    from slidesim.limit_equilibrium import dem_comparison

    geometry, strengths, nu = scene.le_inputs
    roles = {role: name for name, (role, _) in scene.lines.items()}
    sr, bf = roles.get("rupture_surface"), roles.get("buttress")
    toe = None
    t = data["series/time"]
    t_fail = phases.get("triggering")
    if sr is not None and bf is not None and t_fail is not None and len(t):
        thrust = data[f"series/lines/{bf}/force"] @ _down_dip(scene.lines[sr][1])
        before = int(np.searchsorted(t, t_fail)) + 1
        toe = float(np.max(_smooth(t[:before], thrust[:before], SMOOTHING_S, dt)))
    try:
        return dem_comparison(geometry, strengths, nu[0], toe, nu[1])
    except Exception as exc:  # a comparison, never a reason to fail the run
        return {"error": f"{type(exc).__name__}: {exc}"}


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


def outputs_markdown() -> str:
    """docs/outputs.md: the result.h5 registry, then :data:`SUMMARY_KEYS` and
    :data:`CRITERIA_DOC`."""
    from slidesim.io.result_layout import registry_markdown

    return registry_markdown(SUMMARY_KEYS, CRITERIA_DOC)


if __name__ == "__main__":  # pragma: no cover
    print(outputs_markdown(), end="")
