"""``slidesim plot``: redraw the figures of a run from its result file.

Exit codes (:mod:`slidesim.cli_guard`): 0 success, 2 bad input (no such file, not a result
file or a corrupted one, an unknown figure or format).
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from slidesim.cli_guard import guarded

FIGURE_NAMES = ("boundary_forces", "snapshots", "deposit_profile", "energy")
"""The figures of :mod:`slidesim.io.run_figures` (kept here so that --help imports nothing)."""
FORMAT_NAMES = ("png", "pdf", "svg")


def _names(value: str, known: tuple[str, ...], what: str, hint: str) -> list[str]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise click.BadParameter(f"unknown {what} {', '.join(unknown) or '(none given)'}; "
                                 f"choose from {', '.join(known)}", param_hint=hint)
    return names


@click.command("plot")
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--only", "only", default=None, metavar="NAME[,NAME…]",
              help=f"Draw only these figures: {', '.join(FIGURE_NAMES)} (default: all).")
@click.option("--format", "formats", default="png,pdf", show_default=True,
              metavar="FMT[,FMT…]", help=f"File formats, of {', '.join(FORMAT_NAMES)} (PNG "
              "at 200 dpi; PDF and SVG are vector).")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for the figures (default: figures/ beside RESULT).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@guarded()
def plot_command(result: Path, only: str | None, formats: str, out: Path | None,
                 as_json: bool) -> None:
    """Redraw the figures of a run from RESULT (its result.h5): boundary forces (thesis
    fig. 5.11, the static phase in its own panels), snapshots (fig. 5.10, layers, weakened
    disks and the water table), deposit profile and energy."""
    names = _names(only, FIGURE_NAMES, "figure", "--only") if only else list(FIGURE_NAMES)
    fmts = _names(formats, FORMAT_NAMES, "format", "--format")
    from slidesim.errors import InputError
    from slidesim.io.hdf5 import read_result
    from slidesim.io.run_figures import make_figures

    if not result.is_file():
        raise InputError(f"no file {result} (give the result.h5 of `slidesim run`)")
    try:
        res = read_result(result)
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{result} is not a readable result file ({exc}); give the result.h5 "
                         "of `slidesim run`") from None
    folder = out if out is not None else result.parent / "figures"
    paths = make_figures(res, folder, only=names, formats=fmts)
    if as_json:
        click.echo(json.dumps({"ok": True, "figures": [str(p) for p in paths]}))
    else:
        click.echo(f"wrote {len(paths)} files into {folder}: "
                   + ", ".join(p.name for p in paths))
