"""Sections as GIS and CAD tools write them: QGIS GeoJSON, GeoPackage layers, DXF drawings."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from slidesim.case import CaseError, load_case
from slidesim.scene.crosssection import SectionError, validate
from slidesim.scene.section_files import check_crs, from_geojson, load_section

# two layers on a 20° rupture surface, a toe buttress and a head wall (m)
LAYERS = {"L1": [[0, 0], [40, -14.6], [40, -4.6], [0, 10]],
          "L2": [[0, 10], [40, -4.6], [40, 0.4], [0, 15]]}
LINES = {"SR": ("rupture_surface", [[-2, 0.73], [42, -15.33]]),
         "BF": ("buttress", [[40, -14.6], [40, 5]]),
         "HS": ("wall", [[0, 20], [0, 0]])}
CRS_UTM = {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32651"}}

CASE = """\
section: {SECTION}
materials:
  sand: &s {{grains: {{d_min_m: 1.0, d_max_m: 2.0}}, mu_s: 0.4, mu_r: 0.05, sigma_a_n_m: 0.0}}
  clay: *s
solver: {{dt_s: 2.0e-3}}
run: {{duration_s: 5.0}}
{LINES}"""


def _qgis_layers(z: bool = True) -> dict:
    """The domains as QGIS saves a polygon layer: MultiPolygon, fid, Z, a legacy crs member."""
    feats = []
    for i, (name, ring) in enumerate(LAYERS.items()):
        coords = [p + [120.5] if z else p for p in ring + [ring[0]]]
        feats.append({"type": "Feature", "properties": {"fid": i + 1, "name": name,
                                                        "material": "sand" if i == 0 else "clay"},
                      "geometry": {"type": "MultiPolygon", "coordinates": [[coords]]}})
    return {"type": "FeatureCollection", "name": "layers", "crs": CRS_UTM, "features": feats}


def _qgis_lines(role_field: str = "role") -> dict:
    feats = [{"type": "Feature", "properties": {"fid": i + 1, "name": name, role_field: role},
              "geometry": {"type": "MultiLineString", "coordinates": [pts]}}
             for i, (name, (role, pts)) in enumerate(LINES.items())]
    return {"type": "FeatureCollection", "name": "lines", "crs": CRS_UTM, "features": feats}


def test_qgis_layers_and_lines_in_two_files_make_a_valid_case(tmp_path):
    (tmp_path / "layers.geojson").write_text(json.dumps(_qgis_layers()))
    (tmp_path / "lines.geojson").write_text(json.dumps(_qgis_lines()))
    (tmp_path / "case.yaml").write_text(CASE.format(
        SECTION="{file: layers.geojson, lines_file: lines.geojson}", LINES=""))
    loaded = load_case(tmp_path / "case.yaml")
    cs = loaded.section
    assert cs.domain_names == ["L1", "L2"] and cs.line_names == ["SR", "BF", "HS"]
    assert cs.domain("L2").material == "clay"
    assert shapely.get_coordinates(cs.domain("L1").polygon).shape[1] == 2
    assert any("Z coordinates dropped" in n for n in loaded.section.notes)
    np.testing.assert_allclose(cs.line("SR").points, LINES["SR"][1])


def test_attribute_names_are_mapped_with_fields(tmp_path):
    layers = _qgis_layers(z=False)
    for f in layers["features"]:
        f["properties"] = {"unit_id": f["properties"]["name"], "lith": f["properties"]["material"]}
    (tmp_path / "layers.geojson").write_text(json.dumps(layers))
    lines = _qgis_lines(role_field="kind_of_line")
    for f in lines["features"]:
        f["properties"]["unit_id"] = f["properties"].pop("name")
    (tmp_path / "lines.geojson").write_text(json.dumps(lines))
    spec = {"file": "layers.geojson", "lines_file": "lines.geojson",
            "fields": {"name": "unit_id", "material": "lith", "role": "kind_of_line"}}
    cs = load_section(spec, tmp_path)
    assert cs.domain("L2").material == "clay" and cs.line("BF").role == "buttress"


def test_line_roles_may_come_from_the_case(tmp_path):
    lines = _qgis_lines()
    for f in lines["features"]:
        del f["properties"]["role"]
    (tmp_path / "layers.geojson").write_text(json.dumps(_qgis_layers()))
    (tmp_path / "lines.geojson").write_text(json.dumps(lines))
    text = CASE.format(SECTION="{file: layers.geojson, lines_file: lines.geojson}",
                       LINES="lines:\n  SR: {role: rupture_surface}\n  BF: {role: buttress}\n"
                             "  HS: {role: wall}\n")
    (tmp_path / "case.yaml").write_text(text)
    case = load_case(tmp_path / "case.yaml").case
    assert case.line_roles == {"SR": "rupture_surface", "BF": "buttress", "HS": "wall"}
    (tmp_path / "case.yaml").write_text(text.replace("  HS: {role: wall}\n", ""))
    with pytest.raises(CaseError, match="line 'HS': add a 'role' property"):
        load_case(tmp_path / "case.yaml")


def test_multi_part_geometries():
    gj = _qgis_layers(z=False)
    ring = LAYERS["L1"] + [LAYERS["L1"][0]]
    far = [[p[0] + 100, p[1]] for p in ring]
    gj["features"][0]["geometry"]["coordinates"] = [[ring], [far]]
    with pytest.raises(SectionError, match="MultiPolygon of 2 separate parts.*Multipart to "
                                           "Singleparts"):
        from_geojson(gj)
    joined = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "SS", "role": "separation_surface"},
         "geometry": {"type": "MultiLineString",
                      "coordinates": [[[0, 0], [10, -2]], [[10, -2], [30, -2]]]}}]}
    cs = from_geojson(joined)
    np.testing.assert_allclose(cs.line("SS").points, [[0, 0], [10, -2], [30, -2]])
    assert "2 parts joined" in cs.notes[0]
    joined["features"][0]["geometry"]["coordinates"][1] = [[12, -2], [30, -2]]
    with pytest.raises(SectionError, match="MultiLineString of 2 separate parts"):
        from_geojson(joined)


@pytest.mark.parametrize("crs", ["urn:ogc:def:crs:OGC:1.3:CRS84", "urn:ogc:def:crs:EPSG::4326",
                                 "EPSG:4258"])
def test_geographic_crs_is_refused(crs):
    gj = _qgis_layers()
    gj["crs"]["properties"]["name"] = crs
    with pytest.raises(SectionError, match="geographic .* reproject"):
        from_geojson(gj)


def test_projected_crs_passes():
    for crs in ("EPSG:32651", "urn:ogc:def:crs:EPSG::3826", None):
        check_crs(crs, "test")


def test_geopackage_layers(tmp_path):
    pyogrio = pytest.importorskip("pyogrio")
    path = tmp_path / "section.gpkg"
    polys = [shapely.Polygon(r) for r in LAYERS.values()]
    pyogrio.raw.write(path, np.array(shapely.to_wkb(polys), dtype=object),
                      field_data=[np.array(list(LAYERS)), np.array(["sand", "clay"])],
                      fields=["name", "material"], layer="layers", driver="GPKG",
                      geometry_type="Polygon", crs="EPSG:32651")
    lines = [shapely.LineString(p) for _, p in LINES.values()]
    pyogrio.raw.write(path, np.array(shapely.to_wkb(lines), dtype=object),
                      field_data=[np.array(list(LINES)), np.array([r for r, _ in LINES.values()])],
                      fields=["name", "role"], layer="lines", driver="GPKG",
                      geometry_type="LineString", crs="EPSG:32651", append=True)
    cs = load_section({"file": "section.gpkg"}, tmp_path)
    validate(cs, materials={"sand", "clay"})
    assert cs.domain_names == ["L1", "L2"] and cs.line("SR").role == "rupture_surface"
    one = load_section({"file": "section.gpkg", "lines_layer": "lines"}, tmp_path)
    assert one.domain_names == [] and one.line_names == ["SR", "BF", "HS"]
    with pytest.raises(SectionError, match="no layer 'faults'; layers: layers, lines"):
        load_section({"file": "section.gpkg", "domains_layer": "faults"}, tmp_path)


def test_dxf_drawing_in_millimetres(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4  # millimetres
    msp = doc.modelspace()
    for name, ring in LAYERS.items():
        msp.add_lwpolyline([(1000 * x, 1000 * y) for x, y in ring], close=True,
                           dxfattribs={"layer": name})
    for name, (_, pts) in LINES.items():
        (a, b) = pts
        msp.add_line((1000 * a[0], 1000 * a[1]), (1000 * b[0], 1000 * b[1]),
                     dxfattribs={"layer": name})
    doc.saveas(tmp_path / "section.dxf")
    roles = {name: role for name, (role, _) in LINES.items()}
    cs = load_section({"file": "section.dxf"}, tmp_path, line_roles=roles)
    validate(cs, materials=set(LAYERS))
    assert cs.domain("L1").polygon.area == pytest.approx(shapely.Polygon(LAYERS["L1"]).area)
    assert cs.line("BF").role == "buttress" and "millimetres" in cs.notes[0]
    msp.add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=True, dxfattribs={"layer": "L1"})
    doc.saveas(tmp_path / "two.dxf")
    with pytest.raises(SectionError, match="DXF layer 'L1': 2 closed polylines"):
        load_section({"file": "two.dxf"}, tmp_path, line_roles=roles)


def test_corrupt_geopackage_and_dxf(tmp_path):
    pytest.importorskip("pyogrio")
    pytest.importorskip("ezdxf")
    for name in ("bad.gpkg", "bad.dxf"):
        (tmp_path / name).write_bytes(b"\x00garbage" * 10)
        with pytest.raises(SectionError, match="cannot read"):
            load_section({"file": name}, tmp_path)
