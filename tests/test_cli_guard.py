"""Exit codes and the error guard every command shares: no traceback, JSON under --json."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from slidesim.cli import main
from slidesim.cli_guard import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERNAL, EXIT_INTERRUPTED,
                                EXIT_NOT_RELAXED, FiniteFloat, SlidesimGroup, guarded)
from slidesim.errors import InputError, RelaxationFailedError, SolverDivergedError


def _group_raising(exc: BaseException) -> click.Group:
    @click.group(cls=SlidesimGroup)
    def group():
        pass

    @group.command("boom")
    @click.option("--json", "as_json", is_flag=True)
    @guarded(lambda kwargs: "resume with: slidesim run CASE --resume")
    def boom(as_json):
        raise exc

    return group


@pytest.mark.parametrize("exc, code, words", [
    (InputError("mu_s must be ≥ 0"), EXIT_BAD_INPUT, "bad input: mu_s"),
    (SolverDivergedError("NaN at step 12"), EXIT_FAILED, "the run failed: NaN"),
    (RelaxationFailedError("max velocity 3 m/s > 0.01 m/s"), EXIT_NOT_RELAXED, "did not relax"),
    (PermissionError(13, "Permission denied", "/ro/out"), EXIT_BAD_INPUT, "cannot write /ro/out"),
    (TypeError("unsupported format string passed to NoneType"), EXIT_INTERNAL, "internal error"),
    (KeyboardInterrupt(), EXIT_INTERRUPTED, "interrupted; resume with"),
])
@pytest.mark.parametrize("as_json", [False, True])
def test_every_exception_maps_to_its_exit_code_without_traceback(exc, code, words, as_json,
                                                                 monkeypatch):
    monkeypatch.delenv("SLIDESIM_DEBUG", raising=False)
    result = CliRunner().invoke(_group_raising(exc), ["boom"] + (["--json"] if as_json else []))
    assert result.exit_code == code, result.output
    assert isinstance(result.exception, SystemExit)  # not the original exception: no traceback
    assert "Traceback" not in result.output
    if as_json:
        payload = json.loads(result.stdout)
        assert payload["ok"] is False and payload["exit_code"] == code and words in payload["error"]
    else:
        assert words in result.stderr and result.stdout == ""


def test_internal_error_is_one_line_naming_the_place():
    result = CliRunner().invoke(_group_raising(ZeroDivisionError("float division by zero")),
                                ["boom"])
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "ZeroDivisionError" in lines[0] and "test_cli_guard.py:" in lines[0]


def test_debug_variable_lets_the_traceback_through(monkeypatch):
    monkeypatch.setenv("SLIDESIM_DEBUG", "1")
    result = CliRunner().invoke(_group_raising(ZeroDivisionError("x")), ["boom"])
    assert isinstance(result.exception, ZeroDivisionError)


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "NaN", "abc", ""])
def test_finite_float_refuses_non_numbers(text):
    with pytest.raises(click.BadParameter):
        FiniteFloat(min=0).convert(text, None, None)


def test_finite_float_bounds():
    t = FiniteFloat(min=0, min_open=True, max=90)
    assert t.convert("1e-3", None, None) == 1e-3 and t.convert("90", None, None) == 90
    for bad in ("0", "-1", "90.5"):
        with pytest.raises(click.BadParameter):
            t.convert(bad, None, None)


@pytest.mark.parametrize("args", [
    ["biaxial", "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--dt", "nan"],
    ["biaxial", "--mu-s", "inf", "--mu-r", "0.1", "--sigma-a", "1e5"],
    ["biaxial", "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--tolerance", "nan"],
    ["biaxial", "--mu-s", "0.3", "--mu-r", "0.1", "--sigma-a", "1e5", "--pressures", "1e6,nan"],
    ["shear", "--mu-s", "0.3", "--mu-r", "0.1", "--pressure", "inf"],
    ["calibrate", "--phi-peak", "nan", "--cohesion", "1e5"],
    ["calibrate", "--phi-peak", "30", "--cohesion", "-5"],
])
@pytest.mark.parametrize("as_json", [False, True])
def test_bad_number_flags_exit_2_before_any_work(args, as_json, tmp_path):
    out = tmp_path / "out"
    if args[0] in ("biaxial", "shear"):
        args = args + ["--out", str(out)]
    result = CliRunner().invoke(main, args + (["--json"] if as_json else []))
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert not out.exists()  # refused while parsing: no sample built, nothing written
    if as_json:
        assert json.loads(result.stdout)["ok"] is False


@pytest.mark.parametrize("args", [
    ["run", "CASE", "--until", "-1"], ["run", "CASE", "--until", "nan"],
    ["export-vtk", "RESULT", "OUT", "--every", "0"], ["export-vtk", "RESULT", "OUT", "--every", "-3"],
])
def test_run_and_export_flags_are_checked(args, tmp_path):
    args = [str(tmp_path / a) if a.isupper() else a for a in args]
    result = CliRunner().invoke(main, args + ["--json"])
    assert result.exit_code == EXIT_BAD_INPUT
    assert "Invalid value" in json.loads(result.stdout)["error"]


def test_unknown_command_and_option_print_json_under_json():
    for args in (["nosuch", "--json"], ["check", "--nosuch", "--json"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == EXIT_BAD_INPUT
        assert json.loads(result.stdout)["exit_code"] == EXIT_BAD_INPUT


@pytest.mark.parametrize("args", [
    ["check", "MISSING.yaml"],
    ["run", "MISSING.yaml"],
    ["prepare", "MISSING.yaml"],
    ["export-vtk", "MISSING.h5", "OUT"],
    ["calibrate", "--phi-peak", "30", "--cohesion", "1e5", "--table", "MISSING.json"],
    ["sweep", "MISSING.yaml", "--out", "T.json"],
    ["ensemble", "MISSING.yaml", "--out", "OUT"],
    ["bench", "--sizes", "ten"],
    ["verify", "--case", "nosuch"],
    ["biaxial", "--mu-s", "0.3"],
])
def test_every_command_prints_json_on_bad_input(args, tmp_path):
    args = [str(tmp_path / a) if a.isupper() or a.startswith("MISSING") else a for a in args]
    result = CliRunner().invoke(main, args + ["--json"])
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert isinstance(result.exception, SystemExit)
    payload = json.loads(result.stdout)
    assert payload.get("ok", payload.get("valid")) is False


def test_help_does_not_load_the_engine():
    """`slidesim --help` stays fast: the command modules import numba only when they run."""
    import subprocess
    import sys

    code = "import sys, slidesim.cli; print(sorted(m for m in ('numba', 'h5py', 'matplotlib', " \
           "'dask') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_help_texts_name_only_files_in_the_repository():
    """Help texts point to docs/ pages that exist, not to the team's SPEC or INTERFACES."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for name, command in main.commands.items():
        text = CliRunner().invoke(main, [name, "--help"]).output
        assert "SPEC §" not in text and "INTERFACES" not in text, name
        for page in re.findall(r"docs/[\w./-]+\.md", text):
            assert (root / page).is_file(), (name, page)


def test_each_case_file_has_its_own_default_output_folder():
    from pathlib import Path

    from slidesim.cli_run import _default_out

    quick = _default_out(Path("cases/jiufengershan/quick.yaml"))
    full = _default_out(Path("cases/jiufengershan/full.yaml"))
    assert quick != full and quick == Path("runs/jiufengershan-quick")


def test_a_near_zero_limit_equilibrium_height_is_explained():
    from slidesim.cli_run import _le_text

    def fmt(v, unit="", spec=".3g"):
        return "—" if v is None else f"{v:{spec}}{unit}"

    le = {"toe_capacity_model_n": 95e6, "toe_capacity_dem_n": 183e6,
          "critical_water_height_dem_toe_m": 22.5}
    text = _le_text({"critical_water_height_le_m": 0.03}, le, fmt)
    assert "0.0 m with the model's toe (95 MN), which barely holds the dry slab" in text
    assert "22.5 m with the DEM's measured toe (183 MN)" in text
    assert "barely" not in _le_text({"critical_water_height_le_m": 12.0}, le, fmt)


def test_exit_codes_are_defined_once():
    """Only cli_guard defines EXIT_* codes; no module exits with a number written in it."""
    import ast

    package = Path(__file__).resolve().parents[1] / "slidesim"
    defined, literal = [], []
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
                defined += [(path.name, n) for n in names if n.startswith("EXIT_")]
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "exit" and node.args):
                constants = [n for n in ast.walk(node.args[0]) if isinstance(n, ast.Constant)]
                literal += [(path.name, node.lineno) for n in constants if isinstance(n.value, int)]
    assert {module for module, _ in defined} == {"cli_guard.py"}
    assert literal == []
