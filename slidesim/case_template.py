"""The documented case file ``slidesim init`` writes for a simple layered slope.

Every key of the case is written with a comment saying what it is, its unit and where the docs
explain it, so that the file is the user's first reference. Values not given as options are the
project's defaults (docs/case-schema.md), except where a comment says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from slidesim.case import DT_SAFETY, GRAVITY_M_S2


@dataclass(frozen=True)
class SlopeOptions:
    """What ``slidesim init`` asks for (SI units; angles in degrees)."""

    dip_deg: float = 21.0
    length_m: float = 300.0
    thicknesses_m: tuple[float, ...] = (10.0, 10.0)
    d_min_m: float = 2.0
    d_max_m: float = 5.0
    density_kg_m3: float = 2600.0
    mu_s: float = 0.3
    mu_r: float = 0.1
    sigma_a_n_m: float = 1.0e5
    sr_mu_s: float = 0.3
    water_height_m: float | None = None
    rise_rate_m_s: float = 0.5
    seed: int = 1

    @property
    def final_water_height_m(self) -> float:
        """The height the table rises to: given, or 1.5 × the slab's thickness."""
        return self.water_height_m if self.water_height_m is not None else \
            1.5 * float(sum(self.thicknesses_m))

    @property
    def dt_s(self) -> float:
        """Δt: a quarter of the stability bound DT_SAFETY·sqrt(r_min/g), at most 4 ms."""
        bound = DT_SAFETY * math.sqrt(0.5 * self.d_min_m / GRAVITY_M_S2)
        return float(f"{min(4e-3, 0.25 * bound):.2g}")


def simple_case_text(o: SlopeOptions, section_file: str = "section.geojson") -> str:
    """YAML text of a case for the slope of :func:`slidesim.scene.template.simple_slope`."""
    layers = list(range(1, len(o.thicknesses_m) + 1))
    total = sum(o.thicknesses_m)
    rise_time = o.final_water_height_m / o.rise_rate_m_s
    others = "".join(f"  L{k}: *layer\n" for k in layers[1:])
    return f"""\
# A layered slope on a planar rupture surface, written by `slidesim init`.
# Check it:   slidesim check case.yaml      (every error names the field and the fix)
# Run it:     slidesim run case.yaml --out run
# Keys and units: docs/case-schema.md; the model: docs/engine.md, docs/loads.md.
description: >-
  {len(layers)} layer(s), {total:g} m in all, on a rupture surface dipping {o.dip_deg:g} deg over
  {o.length_m:g} m; d {o.d_min_m:g}-{o.d_max_m:g} m; a water table rising to
  {o.final_water_height_m:g} m at {o.rise_rate_m_s:g} m/s.

section:
  # Layers L1 (bottom) ... and the lines SR (rupture surface), BF (frontal buttress),
  # SS (separation surface and runout floor), HS (head wall). Edit it in QGIS: docs/sections.md.
  file: {section_file}

materials:
  # One material per layer (the layer's name). Contact parameters (docs/engine.md):
  #   mu_s sliding friction, mu_r rolling friction (dimensionless),
  #   sigma_a_n_m bond strength per metre of contact (N/m); calibration: docs/calibration.md.
  L1: &layer
    density_kg_m3: {o.density_kg_m3:g}
    grains: {{d_min_m: {o.d_min_m:g}, d_max_m: {o.d_max_m:g}, law: uniform_volume}}
    mu_s: {o.mu_s:g}
    mu_r: {o.mu_r:g}
    sigma_a_n_m: {o.sigma_a_n_m:g}
{others}
lines:
  # Strength of the named lines. SR starts at its residual, friction-only strength
  # (tan {math.degrees(math.atan(o.sr_mu_s)):.1f} deg): the slab rests on it and against BF.
  SR: {{mu_s: {o.sr_mu_s:g}, mu_r: {o.mu_r:g}, sigma_a_n_m: 0.0}}
  BF: {{mu_s: 0.7, mu_r: {o.mu_r:g}, sigma_a_n_m: {o.sigma_a_n_m:g},
        residual: {{mu_s: 0.5, sigma_a_n_m: 0.0}}}}
  SS: {{mu_s: 0.2, mu_r: {o.mu_r:g}, sigma_a_n_m: 0.0}}
  HS: {{mu_s: 0.0}}

triggers:
  water_table:
    # Parallel to SR, rising from 0 to final_height_m (m above SR) at rise_rate_m_s; below it
    # the disks carry buoyancy (docs/loads.md). Slow enough to be quasi-static.
    rise_rate_m_s: {o.rise_rate_m_s:g}
    final_height_m: {o.final_water_height_m:g}

solver:
  # Delta t (s): a quarter of the stability bound 0.05 sqrt(r_min/g) for r_min = {0.5 * o.d_min_m:g} m.
  # Tolerance and sweeps: the project's defaults (docs/engine.md, "Solvers").
  dt_s: {o.dt_s:g}

run:
  preparation:
    deposition: {{seed: {o.seed}}}
    # The slab creeps down SR onto BF and is cemented at rest (docs/preparation.md).
    relaxation: {{max_velocity_m_s: 0.02, kinetic_energy_ratio: 1.0e-4, max_time_s: 30.0,
                 method: creep, cement_lines_at_rest: [BF]}}
  duration_s: {math.ceil(3 * rise_time):g}   # an upper bound: 3 x the rise time
  stop: {{kinetic_energy_j: 1.0e4, max_velocity_m_s: 0.05}}
  output_interval_s: 1.0
  seed: {o.seed}
"""
