"""Cross-sections: constructors and every validation error class (messages name feature + fix)."""

import json

import numpy as np
import pytest
import shapely

from slidesim.scene.crosssection import (
    CrossSection,
    SectionError,
    reference_section,
    unsupported_points,
    validate,
)
from slidesim.scene.section_files import from_geojson, load_section

BOX = {
    "domains": [{"name": "A", "material": "sand", "polygon": [[0, 0], [20, 0], [20, 10], [0, 10]]}],
    "lines": [{"name": "floor", "role": "wall", "points": [[-5, 0], [25, 0]]}],
}


def _mapping(**changes):
    d = json.loads(json.dumps(BOX))
    d.update(changes)
    return d


def test_from_mapping_lookup_and_bounds():
    cs = CrossSection.from_mapping(BOX)
    assert cs.domain("A").material == "sand"
    assert cs.line("floor").role == "wall"
    assert cs.line("floor").points.shape == (2, 2)
    assert cs.bounds == (-5.0, 0.0, 25.0, 10.0)
    validate(cs, materials={"sand"})
    with pytest.raises(KeyError, match="no domain named 'B'"):
        cs.domain("B")


def test_geojson_wkt_and_mapping_agree(tmp_path):
    gj = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"kind": "domain", "name": "A", "material": "sand"},
         "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [20, 0], [20, 10], [0, 10], [0, 0]]]}},
        {"type": "Feature", "properties": {"kind": "line", "name": "floor", "role": "wall"},
         "geometry": {"type": "LineString", "coordinates": [[-5, 0], [25, 0]]}},
    ]}
    (tmp_path / "s.geojson").write_text(json.dumps(gj))
    (tmp_path / "s.wkt").write_text(
        "# a box on a floor\n"
        "domain A sand POLYGON ((0 0, 20 0, 20 10, 0 10, 0 0))\n"
        "line floor wall LINESTRING (-5 0, 25 0)  # the floor\n")
    (tmp_path / "s.json").write_text(json.dumps(BOX))
    sections = [load_section({"file": f}, tmp_path) for f in ("s.geojson", "s.wkt", "s.json")]
    sections.append(load_section(BOX, tmp_path))
    sections.append(CrossSection.from_wkt({"A": ("POLYGON ((0 0, 20 0, 20 10, 0 10, 0 0))", "sand")},
                                          {"floor": ("LINESTRING (-5 0, 25 0)", "wall")}))
    for cs in sections:
        validate(cs)
        assert cs.domain("A").polygon.equals(shapely.box(0, 0, 20, 10))
        np.testing.assert_allclose(cs.line("floor").points, [[-5, 0], [25, 0]])


def test_missing_file_and_bad_wkt(tmp_path):
    with pytest.raises(SectionError, match="not found"):
        load_section({"file": "nope.geojson"}, tmp_path)
    with pytest.raises(SectionError, match="cannot parse WKT"):
        CrossSection.from_wkt({"A": ("POLYGON ((0 0, 1", "sand")})


def test_invalid_polygon_names_reason_and_fix():
    bowtie = _mapping(domains=[{"name": "bow", "material": "sand",
                                "polygon": [[0, 0], [10, 10], [10, 0], [0, 10]]}])
    with pytest.raises(SectionError) as e:
        validate(CrossSection.from_mapping(bowtie))
    msg = str(e.value)
    assert "domain 'bow'" in msg and "Self-intersection" in msg and "does not cross itself" in msg


def test_overlapping_domains():
    d = _mapping(domains=BOX["domains"] + [
        {"name": "B", "material": "sand", "polygon": [[10, 5], [30, 5], [30, 20], [10, 20]]}])
    with pytest.raises(SectionError) as e:
        validate(CrossSection.from_mapping(d))
    assert "domains 'A' and 'B' overlap" in str(e.value) and "share an edge" in str(e.value)


def test_touching_domains_do_not_overlap():
    d = _mapping(domains=BOX["domains"] + [
        {"name": "B", "material": "sand", "polygon": [[0, 10], [20, 10], [20, 15], [0, 15]]}])
    validate(CrossSection.from_mapping(d))  # B rests on A


def test_unsupported_domain():
    floating = _mapping(domains=BOX["domains"] + [
        {"name": "float", "material": "sand", "polygon": [[30, 20], [40, 20], [40, 30], [30, 30]]}])
    cs = CrossSection.from_mapping(floating)
    with pytest.raises(SectionError) as e:
        validate(cs)
    msg = str(e.value)
    assert "domain 'float' is not supported from below" in msg
    assert "grains could fall out" in msg and "add a line along its base" in msg
    assert "domain 'A'" not in msg
    bad = unsupported_points(cs, "float", 1e-3)
    assert len(bad) >= 2 and np.allclose(bad[:, 1], 20, atol=1e-3)


def test_partly_supported_domain_reports_the_gap():
    # the floor only covers half of the base
    d = _mapping(lines=[{"name": "floor", "role": "wall", "points": [[-5, 0], [10, 0]]}])
    with pytest.raises(SectionError, match="domain 'A' is not supported") as e:
        validate(CrossSection.from_mapping(d))
    assert "near (1" in str(e.value)  # a point with x in 10…20


def test_unknown_material_and_duplicates():
    with pytest.raises(SectionError) as e:
        validate(CrossSection.from_mapping(BOX), materials={"clay"})
    assert "domain 'A' uses unknown material 'sand'" in str(e.value) and "clay" in str(e.value)
    dup = _mapping(lines=BOX["lines"] + [{"name": "A", "role": "wall", "points": [[0, 0], [1, 0]]}])
    with pytest.raises(SectionError, match="duplicate name 'A'.*rename all but one"):
        validate(CrossSection.from_mapping(dup))


def test_line_with_one_point():
    d = _mapping(lines=BOX["lines"] + [{"name": "stub", "role": "wall", "points": [[3, 3]]}])
    with pytest.raises(SectionError, match="line 'stub' has 1 point.*at least 2"):
        validate(CrossSection.from_mapping(d))


def test_degrees_are_rejected():
    deg = {"domains": [{"name": "A", "material": "sand",
                        "polygon": [[120.80, 23.90], [120.81, 23.89], [120.81, 23.90]]}],
           "lines": [{"name": "SR", "role": "rupture_surface",
                      "points": [[120.80, 23.90], [120.81, 23.89]]}]}
    with pytest.raises(SectionError) as e:
        validate(CrossSection.from_mapping(deg))
    assert "look like longitude/latitude in degrees" in str(e.value)
    assert "reproject to metres (e.g. UTM)" in str(e.value)


def test_geojson_feature_errors():
    gj = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"kind": "domain", "name": "A"},
         "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]}}]}
    assert from_geojson(gj).domain("A").material == "A"  # no material: the domain's name
    gj["features"].append({"type": "Feature", "properties": {"name": "SR"},
                           "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 0]]}})
    with pytest.raises(SectionError, match="line 'SR': add a 'role' property .* lines.SR.role"):
        from_geojson(gj)
    assert from_geojson(gj, line_roles={"SR": "rupture_surface"}).line("SR").role == \
        "rupture_surface"
    gj["features"][0]["properties"] = {"kind": "blob", "name": "A"}
    with pytest.raises(SectionError, match="'kind' must be 'domain' or 'line'"):
        from_geojson(gj)


def test_reference_section_dimensions():
    cs = reference_section()
    validate(cs)
    assert cs.domain_names == ["L1", "L2", "L3", "L4", "L5"]
    assert {ln.name: ln.role for ln in cs.lines} == {
        "SR": "rupture_surface", "BF": "buttress", "SS": "separation_surface", "HS": "wall"}
    sr = cs.line("SR").points
    assert np.degrees(np.arctan2(sr[0, 1] - sr[1, 1], sr[1, 0] - sr[0, 0])) == pytest.approx(21.0, abs=0.05)
    assert np.linalg.norm(sr[1] - sr[0]) == pytest.approx(1500, rel=1e-3)
    for d in cs.domains:  # ≈ 1500 m × 10 m each
        assert d.polygon.area == pytest.approx(15000, rel=0.02)


def test_plot_section_writes_png(tmp_path):
    from slidesim.io.section_figures import plot_section

    path = plot_section(reference_section(), tmp_path / "section.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------- unreadable section files
_POLY = {"type": "Polygon", "coordinates": [[[0, 0], [20, 0], [20, 10], [0, 10], [0, 0]]]}


def _feature(geometry, **props):
    return {"type": "Feature", "properties": {"kind": "domain", "name": "A", "material": "sand",
                                              **props}, "geometry": geometry}


def _collection(*features):
    return json.dumps({"type": "FeatureCollection", "features": list(features)})


@pytest.mark.parametrize("text, words", [
    ("", "is empty"),
    ('{"type": "FeatureCollection", "features": [{"type": "Fea', "not valid JSON"),
    ("\x00\x01binary", "not valid JSON"),
    ("[1, 2]", "got a JSON list"),
    ('{"type": "FeatureCollection", "features": 5}', "'features' must be a list"),
    (_collection(3), "feature #0: expected a GeoJSON Feature"),
    (_collection(_feature(None)), "no geometry"),
    (_collection({"type": "Feature", "properties": {"kind": "domain", "name": "A",
                                                    "material": "sand"}}), "no geometry"),
    (_collection(_feature({"type": "Polygon", "coordinates": [[["a", "b"], ["c", "d"],
                                                                 ["e", "f"], ["a", "b"]]]})),
     "malformed Polygon"),
    (_collection(_feature({"type": "Polygon", "coordinates": [[[0, 0], [1, 1]]]})),
     "malformed Polygon"),
    (_collection(_feature({"type": "Polygon", "coordinates": [[[0, 0], [9, 0], [float("nan"), 5],
                                                                 [0, 0]]]})), "non-finite"),
])
def test_unreadable_geojson_is_a_section_error(tmp_path, text, words):
    path = tmp_path / "s.geojson"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SectionError, match=words):
        load_section({"file": "s.geojson"}, tmp_path)


def test_non_utf8_and_byte_order_mark(tmp_path):
    path = tmp_path / "s.geojson"
    path.write_bytes(b"\xff\xfe{}")
    with pytest.raises(SectionError, match="not UTF-8"):
        load_section({"file": "s.geojson"}, tmp_path)
    path.write_text("\ufeff" + _collection(_feature(_POLY)), encoding="utf-8")
    assert load_section({"file": "s.geojson"}, tmp_path).domain_names == ["A"]


@pytest.mark.parametrize("mapping, words", [
    ({"domains": [{"name": "A", "material": "s", "polygon": [["a", 1], [2, 3], [4, 5]]}]},
     "list of \\[x, y\\] numbers"),
    ({"domains": [{"name": "A", "material": "s", "polygon": [[0, 0], [1, float("inf")], [2, 0]]}]},
     "non-finite"),
    ({"domains": "A"}, "'domains' must be a list"),
    ({"lines": [{"name": "L", "role": "wall", "points": [[0, 0], [1]]}]}, "list of"),
])
def test_malformed_mapping_is_a_section_error(mapping, words):
    with pytest.raises(SectionError, match=words):
        CrossSection.from_mapping(mapping)


def test_zero_area_and_nan_polygons_get_their_own_fix():
    flat = _mapping(domains=[{"name": "flat", "material": "sand",
                              "polygon": [[0, 0], [10, 0], [20, 0]]}])
    with pytest.raises(SectionError, match="zero area; give at least 3 non-collinear"):
        validate(CrossSection.from_mapping(flat))


def test_a_name_used_three_times_is_reported_once():
    lines = BOX["lines"] + [{"name": "A", "role": "wall", "points": [[0, 0], [1, 0]]},
                            {"name": "A", "role": "wall", "points": [[0, 1], [1, 1]]}]
    with pytest.raises(SectionError) as e:
        validate(CrossSection.from_mapping(_mapping(lines=lines)))
    assert str(e.value).count("duplicate name 'A'") == 1 and "(3 features)" in str(e.value)


def test_a_small_section_in_metres_is_not_called_degrees():
    from slidesim.scene.crosssection import looks_like_degrees

    assert looks_like_degrees([[120.1, 23.8], [120.12, 23.81]])          # lon/lat, 0.02° across
    assert not looks_like_degrees([[0, 0], [20, 0], [20, 10]])            # a 20 m lab slope
    assert not looks_like_degrees([[0, 0], [1400, 537]])
