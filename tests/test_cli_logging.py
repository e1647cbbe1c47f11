"""-v/-q and the `slidesim` logger: INFO by default, -q only warnings and errors, -v debug lines;
logs on stderr, so stdout stays the command's output (one JSON object under --json)."""

from __future__ import annotations

import json
import logging
import warnings
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from slidesim.cli import main
from slidesim.cli_guard import SlidesimGroup, guarded
from slidesim.cli_logging import LOGGER_NAME, verbosity_options

CASE = Path(__file__).resolve().parent / "io" / "data" / "tiny_case.yaml"


def _group() -> click.Group:
    @click.group(cls=SlidesimGroup)
    @verbosity_options
    def group():
        pass

    @group.command("work")
    @click.option("--json", "as_json", is_flag=True)
    @guarded()
    def work(as_json):
        log = logging.getLogger(f"{LOGGER_NAME}.scene.prepare")
        log.debug("scene cache hit: c.npz")
        log.info("depositing ...")
        log.warning("ignoring unreadable scene cache c.npz")
        warnings.warn("Gauss–Seidel did not converge at t = 1 s", RuntimeWarning)
        click.echo(json.dumps({"ok": True}) if as_json else "the result")

    verbosity_options(work)
    return group


@pytest.mark.parametrize("args, shown, hidden", [
    (["work"], ["depositing ...", "warning: ignoring unreadable"], ["debug"]),
    (["-q", "work"], ["warning: ignoring unreadable", "warning: Gauss–Seidel did not converge"],
     ["depositing", "debug"]),
    (["work", "-q"], ["warning: ignoring unreadable"], ["depositing", "debug"]),
    (["-v", "work"], ["debug [scene.prepare]: scene cache hit: c.npz", "depositing ..."], []),
    (["work", "--verbose"], ["debug [scene.prepare]: scene cache hit"], []),
    (["-q", "work", "-v"], ["debug [scene.prepare]", "depositing"], []),  # the last one wins
    (["-v", "work", "-q"], ["warning: ignoring"], ["depositing", "debug"]),
])
@pytest.mark.parametrize("as_json", [False, True])
def test_levels_and_where_the_lines_go(args, shown, hidden, as_json):
    result = CliRunner().invoke(_group(), args + (["--json"] if as_json else []))
    assert result.exit_code == 0, result.output
    for words in shown:
        assert words in result.stderr, result.stderr
    for words in hidden:
        assert words not in result.stderr, result.stderr
    assert "warnings.warn" not in result.stderr  # a warning is one line, not Python's two
    if as_json:
        assert json.loads(result.stdout) == {"ok": True}
    else:
        assert result.stdout == "the result\n"


def test_a_command_invoked_on_its_own_logs_too():
    """Without the group (a test, ``python -m slidesim.cli_run``) the guard installs the
    handler, at the level of the command's own -v/-q."""
    work = _group().commands["work"]
    assert "depositing ..." in CliRunner().invoke(work, []).stderr
    quiet = CliRunner().invoke(work, ["-q"])
    assert "depositing" not in quiet.stderr and "warning: ignoring" in quiet.stderr


def test_the_logger_is_left_as_it_was_found():
    logger = logging.getLogger(LOGGER_NAME)
    before = (logger.level, list(logger.handlers))
    CliRunner().invoke(_group(), ["-v", "work"])
    assert (logger.level, list(logger.handlers)) == before


def test_errors_are_printed_under_quiet():
    result = CliRunner().invoke(main, ["-q", "check", "MISSING.yaml"])
    assert result.exit_code == 2 and "MISSING.yaml" in result.stderr


def test_every_command_takes_v_and_q():
    for name, command in main.commands.items():
        options = {opt for p in command.params for opt in p.opts}
        assert {"-v", "--verbose", "-q", "--quiet"} <= options, name


def test_run_quiet_verbose_and_json(tmp_path):
    """The tiny case end to end: -v names the cache and the solver settings, -q hides the
    preparation lines and the progress bar, --json keeps stdout one JSON object."""
    runner = CliRunner()
    cache = ["--cache-dir", str(tmp_path / "cache"), "--no-vtk"]
    first = runner.invoke(main, ["-v", "run", str(CASE), "--out", str(tmp_path / "a"), "--json",
                                 *cache])
    assert first.exit_code == 0, first.output
    assert json.loads(first.stdout)["status"] == "equilibrium"
    assert "debug [scene.prepare]: scene cache miss" in first.stderr
    assert "debug [scene.prepare]: preparation timings: deposit" in first.stderr
    assert "debug [run]: solver: gauss_seidel, dt" in first.stderr
    quiet = runner.invoke(main, ["-q", "run", str(CASE), "--out", str(tmp_path / "b"), *cache])
    assert quiet.exit_code == 0, quiet.output
    assert quiet.stdout.startswith("run equilibrium")
    assert "[prepare]" not in quiet.stderr and "simulated time" not in quiet.stderr
    assert "debug" not in quiet.stderr
    default = runner.invoke(main, ["run", str(CASE), "--out", str(tmp_path / "c"), *cache])
    assert default.exit_code == 0, default.output
    assert "[prepare] cache: " in default.stderr and "hit True" in default.stderr
    assert "debug" not in default.stderr
