"""A simple layered slope, the starting point of ``slidesim init``.

The geometry is the reference section's (SPEC §6) with every dimension a parameter: a planar
rupture surface ``SR`` dipping at ``dip_deg`` over ``length_m`` (measured along the dip), layers
``L1`` (bottom) … parallel to it with the given thicknesses (measured normal to SR), closed
upslope by the head wall ``HS`` normal to SR and downslope by the frontal buttress ``BF`` rising
at ``BUTTRESS_DEG`` from SR's toe; a separation surface ``SS`` leads from BF's crest down to a
flat runout floor and up a far slope that keeps the deposit in the box.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from slidesim.scene.crosssection import CrossSection, Domain, SectionError, SectionLine

BUTTRESS_DEG = 40.6
"""Angle of the buttress above the horizontal (degrees): the reference section's BF,
(1400, 0) → (1470, 60)."""

BUTTRESS_MARGIN = 1.2
"""BF rises this many times above the slab's top, so that the slab rests against it."""


def simple_slope(dip_deg: float, length_m: float, thicknesses_m: list[float],
                 materials: list[str] | None = None) -> CrossSection:
    """Layers on a planar rupture surface (see the module docstring); all lengths in m.

    ``materials[k]`` is the material of layer ``L{k+1}`` (default: the layer's name).
    """
    if not 0 < dip_deg < BUTTRESS_DEG:
        raise SectionError(f"dip {dip_deg:g}° must be between 0 and the buttress' "
                           f"{BUTTRESS_DEG:g}°")
    if not (length_m > 0 and thicknesses_m and all(h > 0 for h in thicknesses_m)):
        raise SectionError("give a positive length and positive layer thicknesses (m)")
    total = float(sum(thicknesses_m))
    if total > 0.5 * length_m:
        raise SectionError(f"the slab ({total:g} m thick) is more than half as thick as it is "
                           f"long ({length_m:g} m); lengthen it or use thinner layers")
    dip = math.radians(dip_deg)
    a = np.array([0.0, length_m * math.sin(dip)])
    b = np.array([length_m * math.cos(dip), 0.0])
    t = (b - a) / length_m
    n = np.array([-t[1], t[0]])  # upward normal to SR
    bf_dir = np.array([math.cos(math.radians(BUTTRESS_DEG)), math.sin(math.radians(BUTTRESS_DEG))])
    along_bf = 1.0 / float(bf_dir @ n)  # length along BF per metre normal to SR
    bf_end = b + BUTTRESS_MARGIN * total * along_bf * bf_dir
    names = [f"L{k + 1}" for k in range(len(thicknesses_m))]
    materials = materials or names
    domains, s0 = [], 0.0
    for name, material, h in zip(names, materials, thicknesses_m):
        s1 = s0 + h
        ring = [a + s0 * n, b + s0 * along_bf * bf_dir, b + s1 * along_bf * bf_dir, a + s1 * n]
        domains.append(Domain(name, shapely.Polygon(ring), material))
        s0 = s1
    floor_y = -0.1 * length_m
    x0 = float(bf_end[0])
    ss = np.array([bf_end, [x0 + 0.3 * length_m, floor_y], [x0 + 1.5 * length_m, floor_y],
                   [x0 + 1.9 * length_m, floor_y + 0.3 * length_m]])
    lines = [
        SectionLine("SR", "rupture_surface", np.array([a, b])),
        SectionLine("BF", "buttress", np.array([b, bf_end])),
        SectionLine("SS", "separation_surface", ss),
        SectionLine("HS", "wall", np.array([a, a + BUTTRESS_MARGIN * total * n])),
    ]
    return CrossSection(domains, lines)


def to_geojson(section: CrossSection) -> dict:
    """The section as a GeoJSON FeatureCollection (the format of ``section.file``)."""
    feats = []
    for d in section.domains:
        ring = [[round(float(x), 6), round(float(y), 6)] for x, y in d.polygon.exterior.coords]
        feats.append({"type": "Feature",
                      "properties": {"kind": "domain", "name": d.name, "material": d.material},
                      "geometry": {"type": "Polygon", "coordinates": [ring]}})
    for ln in section.lines:
        pts = [[round(float(x), 6), round(float(y), 6)] for x, y in ln.points]
        feats.append({"type": "Feature",
                      "properties": {"kind": "line", "name": ln.name, "role": ln.role},
                      "geometry": {"type": "LineString", "coordinates": pts}})
    return {"type": "FeatureCollection", "features": feats}
