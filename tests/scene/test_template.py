"""The simple layered slope of `slidesim init`: its geometry follows the options exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from slidesim.scene.crosssection import SectionError, validate
from slidesim.scene.template import BUTTRESS_DEG, simple_slope, to_geojson
from slidesim.scene.section_files import from_geojson


@pytest.mark.parametrize("dip, length, layers", [
    (21.0, 300.0, [10.0, 10.0]), (10.0, 1500.0, [13.5] * 5), (35.0, 80.0, [3.0, 5.0, 2.0]),
])
def test_layers_dip_and_thicknesses(dip, length, layers):
    cs = simple_slope(dip, length, layers)
    validate(cs)  # supported, not overlapping, valid polygons
    sr = cs.line("SR").points
    assert math.degrees(math.atan2(sr[0, 1] - sr[1, 1], sr[1, 0] - sr[0, 0])) == pytest.approx(dip)
    assert np.linalg.norm(sr[1] - sr[0]) == pytest.approx(length)
    t = (sr[1] - sr[0]) / np.linalg.norm(sr[1] - sr[0])
    normal = np.array([-t[1], t[0]])
    for dom, h, below in zip(cs.domains, layers, np.cumsum([0.0] + layers[:-1])):
        corners = shapely.get_coordinates(dom.polygon)[:-1]
        distances = sorted((corners - sr[0]) @ normal)  # from SR's (infinite) line
        # two corners at the layer's base, two at its top, measured normal to SR
        np.testing.assert_allclose(distances, [below, below, below + h, below + h], atol=1e-9)
    bf = cs.line("BF").points
    assert math.degrees(math.atan2(*(bf[1] - bf[0])[::-1])) == pytest.approx(BUTTRESS_DEG)


def test_round_trip_through_geojson():
    cs = simple_slope(21.0, 300.0, [10.0, 10.0])
    back = from_geojson(to_geojson(cs))
    assert back.domain_names == cs.domain_names and back.line_names == cs.line_names
    for a, b in zip(cs.domains, back.domains):
        assert shapely.symmetric_difference(a.polygon, b.polygon).area < 1e-3  # 1e-6 m rounding


@pytest.mark.parametrize("dip, length, layers, words", [
    (45.0, 300.0, [10.0], "between 0 and the buttress"),
    (21.0, 30.0, [10.0, 10.0], "more than half as thick"),
    (21.0, 300.0, [10.0, -1.0], "positive"),
])
def test_impossible_slopes_are_refused(dip, length, layers, words):
    with pytest.raises(SectionError, match=words):
        simple_slope(dip, length, layers)
