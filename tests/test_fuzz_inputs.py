"""Property-based fuzzing of `slidesim check`: mutated case and section files never end in a
traceback, always print JSON under --json, exit 0 (valid) or 2 (every problem named with a
fix), and write nothing.

The default run tries a few hundred mutations with a fixed derandomised seed (the same inputs on
every CI run); ``pytest -m slow tests/test_fuzz_inputs.py`` tries thousands of fresh ones.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slidesim.cli import main

CASE = {
    "description": "fuzz base: two layers on a 20° slope",
    "section": {
        "domains": [
            {"name": "A", "material": "sand", "polygon": [[0, 0], [40, -14.6], [40, -4.6], [0, 10]]},
            {"name": "B", "material": "clay", "polygon": [[0, 10], [40, -4.6], [40, 0.4], [0, 15]]},
        ],
        "lines": [
            {"name": "SR", "role": "rupture_surface", "points": [[-2, 0.73], [42, -15.33]]},
            {"name": "BF", "role": "buttress", "points": [[40, -14.6], [40, 5]]},
            {"name": "HS", "role": "wall", "points": [[0, 20], [0, 0]]},
        ],
    },
    "materials": {
        "sand": {"grains": {"d_min_m": 1.0, "d_max_m": 2.0}, "mu_s": 0.4, "mu_r": 0.05,
                 "sigma_a_n_m": 0.0, "bond": {"eps_n": 0.02}},
        "clay": {"grains": {"d_min_m": 1.0, "d_max_m": 2.5, "law": "sieve",
                            "sieve": [[1.0, 0.0], [1.8, 0.5], [2.5, 1.0]]},
                 "mu_s": 0.3, "mu_r": 0.1, "sigma_a_n_m": 1.0e5},
    },
    "interactions": [{"between": ["A", "B"], "mu_s": 0.35}],
    "lines": {"SR": {"mu_s": 0.3, "sigma_a_n_m": 1.0e4,
                     "slip_weakening": {"mu_c": 0.1, "d_c_m": 2.0}}},
    "triggers": {"water_table": {"schedule": [[0, 0], [10, 5], [20, 8]], "d_c_m": 1.0},
                 "erosion": {"line": "SR", "window_m": 5.0, "speed_m_s": 1.0}},
    "solver": {"dt_s": 2e-3, "convergence": "mean_impulse_change", "tolerance": 1e-4,
               "max_sweeps": 200},
    "run": {"duration_s": 30.0, "output_interval_s": 1.0, "seed": 3,
            "stop": {"max_velocity_m_s": 0.01},
            "preparation": {"relaxation": {"max_time_s": 10.0}}},
}

GEOJSON = {
    "type": "FeatureCollection",
    "features": [
        {"type": "Feature", "properties": {"kind": "domain", "name": d["name"],
                                           "material": d["material"]},
         "geometry": {"type": "Polygon", "coordinates": [d["polygon"] + [d["polygon"][0]]]}}
        for d in CASE["section"]["domains"]
    ] + [
        {"type": "Feature", "properties": {"kind": "line", "name": ln["name"], "role": ln["role"]},
         "geometry": {"type": "LineString", "coordinates": ln["points"]}}
        for ln in CASE["section"]["lines"]
    ],
}

HOSTILE = st.sampled_from([
    None, True, False, 0, -1, 1, 2**63, -(2**63), 1e308, -1e308, 1e-320, math.nan, math.inf,
    -math.inf, 0.5, "", "x", "1e5", "nan", "/", "../../x", "L/1", "é", "a" * 300, [], {}, [1],
    [[1, 2]], [[0, 0], [1, 1]], [["a", "b"]], {"a": 1}, {"type": "Polygon"},
]) | st.floats(allow_nan=True, allow_infinity=True) | st.integers() | st.text(max_size=8)


def _paths(node, prefix=()):
    """Every (path) into a nested dict/list structure, the root excluded."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(prefix + (i,))
            out.extend(_paths(v, prefix + (i,)))
    return out


@st.composite
def mutated(draw, base):
    """``base`` with one to four mutations: a value replaced, a key deleted, an unknown key
    added, a list element duplicated or a list truncated."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        last = path[-1]
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add", "dup", "cut"]))
        if op == "replace":
            parent[last] = copy.deepcopy(draw(HOSTILE))  # sampled objects are shared
        elif op == "delete":
            del parent[last]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "mu", "dt", "0", ""]))] = copy.deepcopy(draw(HOSTILE))
        elif op == "dup" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[last]))
        elif op == "cut" and isinstance(parent, list):
            del parent[last:]
    return data


def _check_json(folder: Path, case_text: str | bytes) -> tuple[int, dict]:
    """Run `slidesim check --json` on ``case_text`` in ``folder``; assert the contract."""
    path = folder / "case.yaml"
    path.write_bytes(case_text if isinstance(case_text, bytes) else case_text.encode())
    before = sorted(p.name for p in folder.iterdir())
    result = CliRunner().invoke(main, ["check", str(path), "--json"])
    # the guard turns every exception into an exit code: any other exception is a traceback
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{type(result.exception).__name__}: {result.exception}")
    assert result.exit_code in (0, 2), result.output
    assert "Traceback" not in result.output
    payload = json.loads(result.stdout)
    if result.exit_code == 2:
        errors = payload["errors"]
        assert errors and all(e["path"] and e["message"] and e["fix"] for e in errors), payload
    assert sorted(p.name for p in folder.iterdir()) == before  # check writes nothing
    return result.exit_code, payload


def _dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


FAST = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
LONG = settings(max_examples=2500, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def test_the_base_cases_are_valid(tmp_path):
    assert _check_json(tmp_path, _dump(CASE))[0] == 0
    (tmp_path / "s.geojson").write_text(json.dumps(GEOJSON))
    assert _check_json(tmp_path, _dump(dict(CASE, section={"file": "s.geojson"})))[0] == 0


def _case_property(tmp_path, data):
    _check_json(tmp_path, _dump(data))


def _section_property(tmp_path, geo, raw_cut):
    text = json.dumps(geo)  # NaN and Infinity become JSON's non-standard literals
    if raw_cut is not None:
        text = text[: int(raw_cut * len(text))]
    (tmp_path / "s.geojson").write_text(text)
    _check_json(tmp_path, _dump(dict(CASE, section={"file": "s.geojson"})))


def _text_property(tmp_path, cut, flips):
    raw = bytearray(_dump(CASE).encode())
    for pos, byte in flips:
        raw[int(pos * (len(raw) - 1))] = byte
    _check_json(tmp_path, bytes(raw[: int(cut * len(raw))]))


CASES = mutated(CASE)
SECTIONS = mutated(GEOJSON)
CUTS = st.none() | st.floats(0, 1)
FLIPS = st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)), max_size=3)


@FAST
@given(data=CASES)
def test_mutated_case_files(tmp_path, data):
    _case_property(tmp_path, data)


@FAST
@given(geo=SECTIONS, raw_cut=CUTS)
def test_mutated_section_files(tmp_path, geo, raw_cut):
    _section_property(tmp_path, geo, raw_cut)


@settings(FAST, max_examples=60)
@given(cut=st.floats(0, 1), flips=FLIPS)
def test_corrupted_case_text(tmp_path, cut, flips):
    _text_property(tmp_path, cut, flips)


@pytest.mark.slow
@LONG
@given(data=CASES)
def test_mutated_case_files_long(tmp_path, data):
    _case_property(tmp_path, data)


@pytest.mark.slow
@LONG
@given(geo=SECTIONS, raw_cut=CUTS)
def test_mutated_section_files_long(tmp_path, geo, raw_cut):
    _section_property(tmp_path, geo, raw_cut)
