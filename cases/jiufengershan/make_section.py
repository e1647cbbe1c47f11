"""Write the simplified Jiufengershan section as GeoJSON, for a given slab.

    python cases/jiufengershan/make_section.py --layer-thickness 13.5 --out section_thesis.geojson
    python cases/jiufengershan/make_section.py --layer-thickness 10 --out section.geojson

The geometry is ``slidesim.scene.crosssection.reference_section`` (README.md in this folder):
SR, BF, SS fixed; ``--layers`` layers of ``--layer-thickness`` m normal to SR, closed by HS
(1.2 × the slab's thickness, normal to SR) and by BF. Coordinates rounded to 1 µm, shared
vertices identical. The thesis' model (5.3.1) is 5 layers of 13.5 m (67.5 m).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from slidesim.scene.crosssection import reference_section


def _xy(points):
    return [[round(float(x), 6) + 0.0, round(float(y), 6) + 0.0] for x, y in points]


def section_geojson(n_layers: int, layer_thickness: float) -> dict:
    """The FeatureCollection of the reference section with this slab."""
    cs = reference_section(n_layers=n_layers, layer_thickness=layer_thickness)
    features = []
    for dom in cs.domains:
        ring = _xy(dom.polygon.exterior.coords)
        features.append({"type": "Feature",
                         "properties": {"kind": "domain", "name": dom.name, "material": dom.name},
                         "geometry": {"type": "Polygon", "coordinates": [ring]}})
    for line in cs.lines:
        features.append({"type": "Feature",
                         "properties": {"kind": "line", "name": line.name, "role": line.role},
                         "geometry": {"type": "LineString", "coordinates": _xy(line.points)}})
    total = n_layers * layer_thickness
    return {"type": "FeatureCollection",
            "name": f"jiufengershan_reference_section_{total:g}m",
            "description": (f"Simplified Jiufengershan section (SPEC section 6), {n_layers} layers "
                            f"of {layer_thickness:g} m ({total:g} m slab). Local projected metres: x "
                            "along the slide direction, y up. See README.md."),
            "features": features}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layers", type=int, default=5)
    parser.add_argument("--layer-thickness", type=float, default=13.5, help="m, normal to SR")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    text = json.dumps(section_geojson(args.layers, args.layer_thickness), indent=1)
    args.out.write_text(text + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
