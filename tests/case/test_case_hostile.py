"""Hostile case files: each defect class of the hardening issue, refused at `check` with the
field and the fix, exit code 2, JSON under --json, and never a traceback."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from slidesim.case import CaseError, load_case
from slidesim.cli import main

ROOT = Path(__file__).resolve().parents[2]
SECTION = ROOT / "cases" / "jiufengershan" / "section.geojson"

CASE = """\
section: {file: section.geojson}
materials:
  rock: &rock {grains: {d_min_m: 4.0, d_max_m: 9.0}, mu_s: 0.3, mu_r: 0.1, sigma_a_n_m: 1e5}
  L1: *rock
  L2: *rock
  L3: *rock
  L4: *rock
  L5: *rock
solver: {dt_s: 4.0e-3, max_sweeps: 200}
run: {duration_s: 10.0, output_interval_s: 1.0}
"""


@pytest.fixture
def folder(tmp_path):
    shutil.copy(SECTION, tmp_path / "section.geojson")
    return tmp_path


def _check(folder: Path, text: str | bytes):
    path = folder / "case.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    result = CliRunner().invoke(main, ["check", str(path), "--json"])
    assert isinstance(result.exception, (SystemExit, type(None))), result.exception
    payload = json.loads(result.stdout)
    return result.exit_code, payload


def _problems(folder: Path, text: str | bytes) -> list[dict]:
    code, payload = _check(folder, text)
    assert code == 2, payload
    return payload["errors"]


def test_the_base_case_is_valid_and_reports_its_size(folder):
    code, payload = _check(folder, CASE)
    assert code == 0, payload
    size = payload["size_estimate"]
    # quick.yaml's section and grains deposit 1 953 disks; the estimate errs high by design
    assert 1953 <= size["n_disks"] <= 1.25 * 1953
    assert payload["materials"]["rock"]["sigma_a_n_m"] == 1e5  # "1e5" read as a number


@pytest.mark.parametrize("old, new, path, words", [
    ("duration_s: 10.0", "duration_s: .inf", "run.duration_s", "finite"),
    ("duration_s: 10.0", "duration_s: .nan", "run.duration_s", "finite"),
    ("mu_s: 0.3", "mu_s: .inf", "materials.rock.mu_s", "finite"),
    ("mu_s: 0.3", "mu_s: true", "materials.rock.mu_s", "expected a number"),
    ("mu_s: 0.3", "mu_s: '0.3'", "materials.rock.mu_s", "expected a number"),
    ("max_sweeps: 200", "max_sweeps: true", "solver.max_sweeps", "expected an integer"),
    ("max_sweeps: 200", "max_sweeps: 200.5", "solver.max_sweeps", "expected an integer"),
    ("run: {", "run: {seed: yes, ", "run.seed", "expected an integer"),
])
def test_non_finite_and_loosely_typed_values_are_refused(folder, old, new, path, words):
    errors = _problems(folder, CASE.replace(old, new))
    assert any(e["path"] == path and words in e["message"] for e in errors), errors


def test_a_word_for_a_coefficient_gets_no_unit(folder):
    errors = _problems(folder, CASE.replace("mu_s: 0.3", "mu_s: high"))
    assert errors[0]["path"] == "materials.rock.mu_s"  # then L1..L5, which share the anchor
    assert all("expected a number" in e["message"] and "seconds" not in e["fix"] for e in errors)
    (error,) = _problems(folder, CASE.replace("dt_s: 4.0e-3", "dt_s: fast"))
    assert "in seconds" in error["fix"]


def test_nan_in_schedules_and_sieve_tables_is_refused(folder):
    text = CASE + ("triggers:\n  water_table: {schedule: [[0, 0], [10, .nan]]}\n")
    errors = _problems(folder, text)
    assert any(e["path"].startswith("triggers.water_table.schedule") for e in errors), errors
    sieve = CASE.replace("grains: {d_min_m: 4.0, d_max_m: 9.0}",
                         "grains: {d_min_m: 4.0, d_max_m: 9.0, law: sieve, "
                         "sieve: [[4.0, 0.0], [6.0, .nan], [9.0, 1.0]]}")
    errors = _problems(folder, sieve)
    assert any("sieve" in e["path"] and "finite" in e["message"] for e in errors), errors


def test_an_endless_trigger_start_is_refused(folder):
    text = CASE + "triggers:\n  water_table: {rise_rate_m_s: 0.5, final_height_m: 30, start_s: .inf}\n"
    errors = _problems(folder, text)
    assert any(e["path"] == "triggers.water_table.start_s" for e in errors), errors


def test_duplicate_keys_are_refused(folder):
    (error,) = _problems(folder, CASE + "run: {duration_s: 20.0}\n")
    assert "'run' appears twice" in error["message"]


@pytest.mark.parametrize("raw, words", [
    (b"section: {file: x}\nmaterials: \xff\xfe\n", "not UTF-8"),
    (b"- 1\n- 2\n", "expected a mapping"),
    (b"", "expected a mapping"),
    (b"x: !!python/object/apply:os.system ['true']\n", "YAML syntax error"),
])
def test_unreadable_case_files(folder, raw, words):
    (error,) = _problems(folder, raw)
    assert words in error["message"]


def test_a_byte_order_mark_is_accepted(folder):
    code, payload = _check(folder, "\ufeff" + CASE)
    assert code == 0, payload


def test_a_folder_is_not_reported_as_missing(folder):
    (folder / "sub").mkdir()
    (error,) = _problems(folder, CASE.replace("file: section.geojson", "file: sub"))
    assert "is a folder" in error["message"]
    with pytest.raises(CaseError, match="is a folder"):
        load_case(folder)


@pytest.mark.parametrize("name", ["L/1", "L 1", ".", "-x", "a" * 65])
def test_names_that_cannot_become_hdf5_keys_are_refused(folder, name):
    geo = json.loads(SECTION.read_text())
    for feature in geo["features"]:
        if feature["properties"]["name"] == "SS":
            feature["properties"]["name"] = name
    (folder / "section.geojson").write_text(json.dumps(geo))
    errors = _problems(folder, CASE)
    assert any(repr(name) in e["message"] and "HDF5" in e["message"] for e in errors), errors


def test_accelerogram_is_read_by_the_run_parser_at_check(folder):
    base = CASE + "triggers:\n  seismic: {accelerogram: quake.csv}\n"
    (folder / "quake.csv").write_text("station X\nt;ax;ay\n0;0;0\n0.5;1.2;-0.3\n1.0;0;0\n")
    code, payload = _check(folder, base)
    assert code == 0, payload  # semicolons and two header lines: what run reads too
    from slidesim.case import load_case as lc
    from slidesim.run import trigger_end_time

    assert trigger_end_time(lc(folder / "case.yaml")) == pytest.approx(1.0)
    (folder / "quake.csv").write_text("t,ax,ay\n0,0,0\n0.5,oops,1\n")
    (error,) = _problems(folder, base)
    assert error["path"] == "triggers.seismic.accelerogram" and "line 3" in error["message"]
    (folder / "quake.csv").write_bytes(b"\x00\xff\x10binary")
    (error,) = _problems(folder, base)
    assert "not a text file" in error["message"]


def test_an_erosion_window_that_removes_nothing_is_refused(folder):
    beyond = CASE + "triggers:\n  erosion: {line: SS, window_m: 20, speed_m_s: 1, start_m: 1e6}\n"
    (error,) = _problems(folder, beyond)
    assert error["path"] == "triggers.erosion.start_m" and "beyond the end" in error["message"]
    # HS, the head scarp, has the grains on its right: its left side sweeps no domain
    wrong_side = CASE + "triggers:\n  erosion: {line: HS, window_m: 20, speed_m_s: 1}\n"
    errors = _problems(folder, wrong_side)
    assert errors[0]["path"] == "triggers.erosion" and "sweeps no domain" in errors[0]["message"]
    code, _ = _check(folder, CASE + "triggers:\n  erosion: {line: SR, window_m: 20, speed_m_s: 1}\n")
    assert code == 0


def test_a_section_too_big_to_run_is_refused_unless_allowed(folder):
    fine = CASE.replace("d_min_m: 4.0, d_max_m: 9.0", "d_min_m: 0.05, d_max_m: 0.1")
    fine = fine.replace("dt_s: 4.0e-3", "dt_s: 1.0e-4")
    errors = _problems(folder, fine)
    (error,) = [e for e in errors if e["path"] == "run.max_disks"]
    n = int(error["message"].split("about ")[1].split(" disks")[0].replace(",", ""))
    assert n > 10**7 and "set run.max_disks" in error["fix"]
    raised = fine.replace("run: {", f"run: {{max_disks: {10 * n}, ")
    from slidesim.scene.size_estimate import BYTES_PER_DISK, physical_memory_bytes

    if n * BYTES_PER_DISK > physical_memory_bytes():  # 2 kB a disk: 32 GB here
        errors = _problems(folder, raised)  # allowed by count, still above this machine's memory
        assert [e["path"] for e in errors] == ["run"] and "memory" in errors[0]["message"]
    half = CASE.replace("run: {", f"run: {{max_disks: {1000}, ")
    (error,) = _problems(folder, half)  # the limit applies to small cases too: ~2 000 > 1 000
    assert error["path"] == "run.max_disks"


def test_a_bad_wkt_line_gets_a_wkt_fix(folder):
    (folder / "s.wkt").write_text("domain L1 L1 POLYGON ((0 0, 10 0, 10 5\n"
                                  "line SR rupture_surface LINESTRING (0 0, 10 0)\n")
    errors = _problems(folder, CASE.replace("file: section.geojson", "file: s.wkt"))
    assert "cannot parse WKT" in errors[0]["message"]
    assert "POLYGON ((0 0" in errors[0]["fix"] and "cross itself" not in errors[0]["fix"]


def test_a_duplicate_inline_name_is_reported_once(folder):
    inline = """\
section:
  domains:
    - {name: A, material: rock, polygon: [[0, 0], [20, 0], [20, 10], [0, 10]]}
  lines:
    - {name: A, role: rupture_surface, points: [[-1, 0], [21, 0]]}
materials:
  rock: {grains: {d_min_m: 1.0, d_max_m: 2.0}, mu_s: 0.3, mu_r: 0.1, sigma_a_n_m: 0.0}
run: {duration_s: 1.0}
"""
    errors = _problems(folder, inline)
    assert sum("duplicate name" in e["message"] for e in errors) == 1, errors
