"""The ``slidesim`` command line: parse, call the library, print. No physics here.

Exit codes (:mod:`slidesim.cli_guard`, docs/cli.md): 0 success, 1 the run failed (e.g. the
solver diverged), 2 bad input, 3 the slope did not relax, 70 internal error, 130 interrupted.
"""

from __future__ import annotations

import json
import sys

import click

from slidesim import __version__
from slidesim.cli_bench import bench_command
from slidesim.cli_calibrate import calibrate_command, sweep_command
from slidesim.cli_check import check_command
from slidesim.cli_guard import SlidesimGroup, guarded
from slidesim.cli_init import init_command
from slidesim.cli_labtests import biaxial_command, shear_command
from slidesim.cli_logging import verbosity_options
from slidesim.cli_plot import plot_command
from slidesim.cli_prepare import prepare_command
from slidesim.cli_run import export_vtk_command, run_command


@click.group(cls=SlidesimGroup)
@click.version_option(__version__, prog_name="slidesim")
@verbosity_options
def main() -> None:
    """slidesim: NSCD landslide simulation from geological cross-sections.

    -v adds debug lines (solver settings, cache, timings) and -q keeps only warnings and
    errors, before or after the command's name; logs go to stderr (docs/cli.md).
    """


@main.command("verify")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--case", "names", multiple=True,
              help="Run only these cases (repeatable); default: all.")
@guarded()
def verify_command(as_json: bool, names: tuple[str, ...]) -> None:
    """Run the analytic verification suite: expected, measured, error and tolerance per case.

    Exits with code 1 if any case fails.
    """
    from slidesim.verification import CASES, run_suite

    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise click.BadParameter(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(CASES)}",
                                 param_hint="--case")
    rows = run_suite(list(names) or None)
    passed = all(r.passed for r in rows)
    if as_json:
        click.echo(json.dumps({"cases": [r.as_dict() for r in rows], "passed": passed}, indent=1))
    else:
        width = max(len(r.name) for r in rows)
        click.echo(f"{'case':<{width}}  {'expected':>12} {'measured':>12} {'error':>10} "
                   f"{'tolerance':>10}  unit        pass")
        for r in rows:
            click.echo(f"{r.name:<{width}}  {r.expected:>12.6g} {r.measured:>12.6g} "
                       f"{r.error:>10.3g} {r.tolerance:>10.3g}  {r.unit:<10}  "
                       f"{'ok' if r.passed else 'FAIL'}")
        click.echo(f"{sum(r.passed for r in rows)} passed, {sum(not r.passed for r in rows)} failed")
    sys.exit(0 if passed else 1)


for command in (run_command, check_command, prepare_command, biaxial_command, shear_command, export_vtk_command,
                calibrate_command, sweep_command, bench_command, init_command, plot_command):
    main.add_command(command)
for command in main.commands.values():
    verbosity_options(command)  # -v/-q after the command's name too

if __name__ == "__main__":  # pragma: no cover
    main()
