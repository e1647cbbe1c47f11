"""The bundled Jiufengershan sections are what make_section.py writes: the 50 m slab
(section.geojson, 5 × 10 m) and the thesis' slab (section_thesis.geojson, 5 × 13.5 m)."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import shapely

FOLDER = Path(__file__).resolve().parents[1] / "cases" / "jiufengershan"


def _generator():
    spec = importlib.util.spec_from_file_location("make_section", FOLDER / "make_section.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name, thickness", [("section.geojson", 10.0),
                                             ("section_thesis.geojson", 13.5)])
def test_bundled_section_is_the_generated_one(name, thickness):
    written = json.loads((FOLDER / name).read_text())
    made = _generator().section_geojson(5, thickness)
    assert [f["properties"] for f in written["features"]] == [f["properties"] for f in made["features"]]
    for ours, theirs in zip(written["features"], made["features"]):
        np.testing.assert_allclose(np.array(ours["geometry"]["coordinates"], float),
                                   np.array(theirs["geometry"]["coordinates"], float), atol=1e-6)


def test_thesis_slab_is_five_layers_of_13_5_m():
    feats = {f["properties"]["name"]: f for f in json.loads((FOLDER / "section_thesis.geojson").read_text())["features"]}
    a, b = np.array(feats["SR"]["geometry"]["coordinates"], float)
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])
    for k in range(5):
        ring = np.array(feats[f"L{k + 1}"]["geometry"]["coordinates"][0][:-1])
        np.testing.assert_allclose(sorted((ring - a) @ n), [13.5 * k] * 2 + [13.5 * (k + 1)] * 2,
                                   atol=1e-5)
    slab = shapely.union_all([shapely.geometry.shape(feats[f"L{k}"]["geometry"]) for k in range(1, 6)])
    assert 101_000 < slab.area < 103_000  # ≈ 1 500 m × 67.5 m plus the toe wedge
    hs = np.array(feats["HS"]["geometry"]["coordinates"], float)
    assert np.linalg.norm(hs[1] - hs[0]) == pytest.approx(1.2 * 67.5, abs=1e-5)  # above the slab
