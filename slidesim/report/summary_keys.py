"""summary.json's keys and the definitions behind them (end of a run, phases, critical water
height, static-phase checks, energy balance). ``docs/outputs.md`` renders :data:`SUMMARY_KEYS`
and :data:`CRITERIA_DOC` after the layout of result.h5 (:func:`outputs_markdown`;
``python -m slidesim.report.summary_keys > docs/outputs.md``).
"""

from __future__ import annotations

from slidesim.report.phases import (
    DESTABILISATION_SPEED_M_S,
    FAILURE_SPEED_M_S,
    PROPAGATION_SPEED_M_S,
    SMOOTHING_S,
)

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
same section (`slidesim.report.limit_equilibrium.critical_water_height`).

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
     "(slidesim.report.le_comparison.dem_comparison); null without a water table"),
    ("result_file", "", "path of result.h5"),
    ("figures", "", "paths of the figures"),
    ("vtk", "", "path of the .pvd file, or null"),
)
"""Keys of summary.json: (key, units, meaning)."""


def outputs_markdown() -> str:
    """docs/outputs.md: the result.h5 registry, then :data:`SUMMARY_KEYS` and
    :data:`CRITERIA_DOC`."""
    from slidesim.io.result_layout import registry_markdown

    return registry_markdown(SUMMARY_KEYS, CRITERIA_DOC)


if __name__ == "__main__":  # pragma: no cover
    print(outputs_markdown(), end="")
