"""The ``slidesim`` command line: parse, call the library, print. No physics here.

Exit codes: defined once, in :mod:`slidesim.cli_guard` (docs/cli.md).
"""

from __future__ import annotations

import click

from slidesim import __version__
from slidesim.cli_bench import bench_command
from slidesim.cli_calibrate import calibrate_command, sweep_command
from slidesim.cli_check import check_command
from slidesim.cli_ensemble import ensemble_command
from slidesim.cli_guard import SlidesimGroup
from slidesim.cli_init import init_command
from slidesim.cli_labtests import biaxial_command, shear_command
from slidesim.cli_logging import verbosity_options
from slidesim.cli_plot import plot_command
from slidesim.cli_prepare import prepare_command
from slidesim.cli_run import export_vtk_command, run_command
from slidesim.cli_verify import verify_command


@click.group(cls=SlidesimGroup)
@click.version_option(__version__, prog_name="slidesim")
@verbosity_options
def main() -> None:
    """slidesim: NSCD landslide simulation from geological cross-sections.

    -v adds debug lines (solver settings, cache, timings) and -q keeps only warnings and
    errors, before or after the command's name; logs go to stderr (docs/cli.md).
    """


for command in (run_command, check_command, prepare_command, biaxial_command, shear_command, export_vtk_command,
                calibrate_command, sweep_command, ensemble_command, bench_command, init_command,
                plot_command, verify_command):
    main.add_command(command)
for command in main.commands.values():
    verbosity_options(command)  # -v/-q after the command's name too

if __name__ == "__main__":  # pragma: no cover
    main()
