"""The static-phase checks of a run (``static_phase`` in summary.json): ΔT_SR against
μ_SR ΔN'_SR, the along-dip balance with the buttress and SR's mobilisation over the static
phase (definitions in :data:`slidesim.report.summary_keys.CRITERIA_DOC`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from slidesim.report import smoothing
from slidesim.report.phases import DESTABILISATION_SPEED_M_S, SMOOTHING_S


def down_dip(points: np.ndarray) -> np.ndarray:
    """(2,) unit vector along a line's chord, pointing down (the down-dip direction of SR)."""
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
    smooth = smoothing.smooth(t, data["series/mean_velocity"], SMOOTHING_S, dt)
    quiet = np.flatnonzero((smooth < DESTABILISATION_SPEED_M_S) & (level > 0))
    i0 = int(quiet[0]) if len(quiet) else 0
    end_t = phases.get("destabilisation") or phases.get("triggering") or float(t[-1])
    t_end = t[i0] + 0.9 * (end_t - t[i0])
    i1 = int(np.searchsorted(t, t_end))
    i1 = min(max(i1, i0 + 1), len(t) - 1)

    def avg(y, i, forward):
        sl = smoothing.window(t, i, SMOOTHING_S, dt, forward)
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
        d = down_dip(lines[sr][1])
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
    used = smoothing.smooth(t, T / (mu_sr * N), SMOOTHING_S, dt)
    out: dict[str, Any] = {"mobilisation_start": float(used[0]),
                           "mobilisation_min": float(used.min()),
                           "mobilisation_max": float(used.max())}
    at_limit = np.flatnonzero(used >= MOBILISED)
    if len(at_limit) and smoothing.longer_than(t, int(at_limit[0]), 2 * SMOOTHING_S, dt):
        k = int(at_limit[0])
        slope = np.polyfit(N[k:], T[k:], 1)[0]
        out["mobilised_from_water_level_m"] = float(level[i0 + k])
        out["mobilisation_after_limit_min"] = float(used[k:].min())
        out["ratio_slope_dT_dN_over_mu_mobilised"] = float(slope / mu_sr)
    return out
