"""The limit-equilibrium estimate beside the DEM (``critical_water_height_le_m`` and
``limit_equilibrium`` in summary.json): :func:`scene_estimate` at the start of a run (the
case's section with the DEM's solid fraction), :func:`dem_comparison` and, at the end,
:func:`le_comparison` with the toe capacity the DEM reached. The model itself is
:mod:`slidesim.report.limit_equilibrium`."""

from __future__ import annotations

import math

import numpy as np

from slidesim.report.limit_equilibrium import (
    NotApplicable,
    SlabGeometry,
    Strengths,
    critical_water_height,
    factor_of_safety,
)
from slidesim.report.phases import SMOOTHING_S
from slidesim.report.smoothing import smooth
from slidesim.report.static_phase import down_dip


def dem_comparison(geometry: SlabGeometry, strengths: Strengths, dem_solid_fraction: float,
                   dem_toe_capacity_n: float | None,
                   dem_packing_fraction: float | None = None) -> dict:
    """The limit-equilibrium estimate set beside a DEM run of the same section.

    Three estimates of the critical water height (m): ``critical_water_height_m`` from the case
    alone (solid fraction ν of the geometry, the model's toe); ``..._dem_solid_fraction_m``
    with the DEM's ν (its weight and buoyancy); ``..._dem_toe_m`` with the DEM's ν and the toe
    capacity the DEM reached (the largest down-dip buttress thrust before failure): the
    translational mechanism of the thesis (SR at its Coulomb limit, failure once the buttress
    thrust reaches the toe's resistance) with the DEM's toe, which tests the SR and water
    parts of the model apart from its toe. Also the toe capacities (N/m, dry: the model's
    and the DEM's) and the strengths used.

    The DEM slab: ``dem_solid_fraction`` = disk area over the domains' area (its weight);
    ``dem_packing_fraction`` (optional) = the relaxed packing's own ν (disk area over the area
    the packing occupies, :func:`slidesim.scene.relax.packing_solid_fraction`). A relaxed slab
    does not fill its layers (quick.yaml: 0.713 of the domains, at ν = 0.818), so with both
    the DEM slab is modelled with the packing's ν and the thickness H × 0.713 / 0.818: the
    same weight, the DEM's buoyancy per metre of water.
    """
    from dataclasses import replace

    nu = float(dem_packing_fraction) if dem_packing_fraction else float(dem_solid_fraction)
    dem_geometry = replace(geometry, solid_fraction=nu,
                           thickness=geometry.thickness * float(dem_solid_fraction) / nu)
    out = {"solid_fraction_model": geometry.solid_fraction,
           "solid_fraction_dem": float(dem_solid_fraction),
           "packing_fraction_dem": nu, "thickness_dem_m": dem_geometry.thickness,
           "rupture_phi_deg": strengths.rupture.phi_deg,
           "rupture_cohesion_n_m2": strengths.rupture.cohesion}
    for key, geom, strg in (("critical_water_height_m", geometry, strengths),
                            ("critical_water_height_dem_solid_fraction_m", dem_geometry, strengths)):
        out[key] = critical_water_height(geom, strg).height
    dry = factor_of_safety(0.0, dem_geometry, strengths)
    out["toe_capacity_model_n"] = dry.toe_capacity if math.isfinite(dry.toe_capacity) else None
    out["toe_mechanism_model"] = dry.toe_mechanism
    out["fs_dry_dem_solid_fraction"] = dry.factor_of_safety
    out["toe_capacity_dem_n"] = dem_toe_capacity_n
    out["critical_water_height_dem_toe_m"] = None
    if dem_toe_capacity_n is not None:
        given = replace(strengths, toe_capacity_n=float(dem_toe_capacity_n))
        out["critical_water_height_dem_toe_m"] = critical_water_height(dem_geometry, given).height
    return out


def scene_estimate(loaded, sim) -> tuple[float | None, str | None, tuple | None]:
    """The estimate for the prepared scene ``sim`` of a loaded case (a
    :class:`~slidesim.case.LoadedCase`): (critical water height, m, or
    None; why it is missing, or None; the inputs :func:`le_comparison` reuses, (SlabGeometry,
    Strengths, (DEM solid fraction, packing fraction)), or None). No estimate without a water
    table; a section outside the model's scope gives its reason ("not applicable: ...")
    rather than a number for another geometry; any other failure is reported, never raised
    (the estimate is a comparison, never a reason to fail the run)."""
    le = None
    le_error = None
    le_inputs = None
    case, section = loaded.case, loaded.section
    try:
        if case.triggers.water_table is not None:
            le_inputs = (SlabGeometry.from_case(case, section), Strengths.from_case(case),
                         solid_fraction(sim, section))
            le_result = critical_water_height(*le_inputs[:2])
            le = None if le_result.height is None else float(le_result.height)
            if le is None:
                le_error = (f"no root of FS(h_w) = 1 on [0, {le_result.h_max:g}] m: FS dry "
                            f"{le_result.fs_dry:.3g}, at h_max {le_result.fs_max_height:.3g}")
    except NotApplicable as exc:  # another geometry: no number rather than a wrong one
        le_error = f"not applicable: {exc}"
    except Exception as exc:  # the LE estimate is a comparison, never a reason to fail the run
        le_error = f"{type(exc).__name__}: {exc}"
    return le, le_error, le_inputs


def solid_fraction(sim, section) -> tuple[float, float]:
    """ν of the prepared slab: disk area over the area of the cross-section's domains, and
    the packing's own (:func:`slidesim.scene.relax.packing_solid_fraction`)."""
    from slidesim.scene.relax import packing_solid_fraction

    area = sum(float(d.polygon.area) for d in section.domains)
    filled = float(np.sum(np.pi * sim.disks.r ** 2) / area) if area > 0 else float("nan")
    return filled, packing_solid_fraction(sim.disks.x, sim.disks.r)


def le_comparison(scene, data, phases, dt) -> dict | None:
    """:func:`dem_comparison` with the DEM's toe capacity: the largest down-dip buttress
    thrust (smoothed over SMOOTHING_S) before failure."""
    if scene.le_inputs is None:
        return None
    geometry, strengths, nu = scene.le_inputs
    roles = {role: name for name, (role, _) in scene.lines.items()}
    sr, bf = roles.get("rupture_surface"), roles.get("buttress")
    toe = None
    t = data["series/time"]
    t_fail = phases.get("triggering")
    if sr is not None and bf is not None and t_fail is not None and len(t):
        thrust = data[f"series/lines/{bf}/force"] @ down_dip(scene.lines[sr][1])
        before = int(np.searchsorted(t, t_fail)) + 1
        toe = float(np.max(smooth(t[:before], thrust[:before], SMOOTHING_S, dt)))
    try:
        return dem_comparison(geometry, strengths, nu[0], toe, nu[1])
    except Exception as exc:  # a comparison, never a reason to fail the run
        return {"error": f"{type(exc).__name__}: {exc}"}
