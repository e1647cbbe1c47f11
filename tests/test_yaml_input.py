"""Strict YAML reading: duplicate keys refused, exponent floats read as numbers, no object tags."""

from __future__ import annotations

import math

import pytest

from slidesim.yaml_input import YamlInputError, load_yaml


def test_duplicate_key_is_refused_with_both_lines():
    with pytest.raises(YamlInputError) as info:
        load_yaml("run: {duration_s: 1.0}\nsolver: {}\nrun: {duration_s: 2.0}\n")
    assert "'run' appears twice" in str(info.value) and "first at line 1" in str(info.value)
    assert info.value.line == 3


def test_duplicate_key_in_a_nested_mapping_is_refused():
    with pytest.raises(YamlInputError, match="'mu_s' appears twice"):
        load_yaml("materials:\n  rock: {mu_s: 0.3, mu_r: 0.1, mu_s: 0.6}\n")


def test_merge_keys_and_anchors_are_not_duplicates():
    data = load_yaml("base: &b {mu_s: 0.3, mu_r: 0.1}\nrock: {<<: *b, mu_s: 0.5}\n")
    assert data["rock"] == {"mu_s": 0.5, "mu_r": 0.1}


@pytest.mark.parametrize("text, value", [
    ("1e5", 1e5), ("2.5E-3", 2.5e-3), ("-3e+2", -300.0), ("1.0e+5", 1e5), (".5", 0.5),
    ("1.", 1.0), ("1_000.5", 1000.5), ("10", 10), ("0", 0), ("-7", -7),
])
def test_numbers_as_users_write_them(text, value):
    got = load_yaml(f"x: {text}\n")["x"]
    assert got == value and type(got) is type(value)


def test_strings_dates_and_specials_keep_their_yaml_meaning():
    data = load_yaml("a: e5\nb: 1e\nc: '1e5'\nd: true\ne: null\nf: .inf\ng: -.inf\nh: .nan\n")
    assert data["a"] == "e5" and data["b"] == "1e" and data["c"] == "1e5"
    assert data["d"] is True and data["e"] is None
    assert data["f"] == math.inf and data["g"] == -math.inf and math.isnan(data["h"])


def test_python_object_tags_are_refused():
    with pytest.raises(YamlInputError, match="could not determine a constructor"):
        load_yaml("x: !!python/object/apply:os.system ['true']\n")


def test_syntax_error_has_its_position():
    with pytest.raises(YamlInputError) as info:
        load_yaml("section: [unclosed\n")
    assert info.value.line is not None and info.value.column is not None
