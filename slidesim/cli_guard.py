"""What every ``slidesim`` command shares: exit codes, the error guard, finite number flags.

Exit codes (docs/cli.md):

====  =====================================================================================
0     success
1     the computation failed: the solver diverged, a sweep point failed, a check failed
2     bad input: the file, the field and the fix are named; nothing was computed
3     the slope did not relax: the preparation missed a relaxation criterion (named)
70    internal error: a defect of slidesim, reported on one line (``SLIDESIM_DEBUG=1`` shows
      the traceback)
130   interrupted (Ctrl-C); ``run`` says how to ``--resume``
====  =====================================================================================

:func:`guarded` wraps a command's callback so that no error ends in a traceback, and a command
given ``--json`` prints one JSON object on stdout whatever happens. :class:`SlidesimGroup` does
the same for click's own usage errors (a bad flag value with ``--json`` prints JSON too).
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import traceback

import click

from slidesim import __version__
from slidesim.cli_logging import command_logging
from slidesim.errors import (
    InputError,
    RelaxationFailedError,
    SlidesimError,
    SolverDivergedError,
    SolverNotConvergedError,
)

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_NOT_RELAXED = 3
EXIT_INTERNAL = 70
EXIT_INTERRUPTED = 130

DEBUG_ENV = "SLIDESIM_DEBUG"
"""Set to 1 to let internal errors end in their traceback (for a bug report)."""


def emit_error(as_json: bool, message: str, code: int, **extra) -> None:
    """Print an error as text on stderr, or as ``{"ok": false, "error": ..., "exit_code": ...}``
    on stdout with ``--json``; then exit with ``code``."""
    if as_json:
        click.echo(json.dumps({"ok": False, "error": message, "exit_code": code, **extra},
                              ensure_ascii=False, default=str))
    else:
        click.echo(message, err=True)
    sys.exit(code)


EXIT_BROKEN_PIPE = 141
"""128 + SIGPIPE, what a shell reports for a command whose reader closed the pipe."""


def _quiet_broken_pipe() -> None:
    """Leave without a message when stdout's reader has closed it (Python's documented way:
    point stdout at devnull so that the interpreter's final flush does not fail again)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (a test runner's buffer)
        pass
    sys.exit(EXIT_BROKEN_PIPE)


def _case_problems(exc) -> list[dict[str, str]]:
    return exc.as_dicts() if hasattr(exc, "as_dicts") else []


def _classify(exc: BaseException) -> tuple[int, str]:
    """(exit code, one-line message) of an exception raised by a command."""
    from slidesim.case import CaseError

    if isinstance(exc, CaseError):
        return EXIT_BAD_INPUT, str(exc)
    if isinstance(exc, RelaxationFailedError):
        return EXIT_NOT_RELAXED, f"the slope did not relax: {exc}"
    if isinstance(exc, (SolverDivergedError, SolverNotConvergedError)):
        return EXIT_FAILED, f"the run failed: {exc}"
    if isinstance(exc, InputError):
        return EXIT_BAD_INPUT, f"bad input: {exc}"
    if isinstance(exc, SlidesimError):
        return EXIT_FAILED, f"error: {exc}"
    if isinstance(exc, PermissionError):
        return EXIT_BAD_INPUT, (f"bad input: cannot write {exc.filename or ''}: permission denied "
                                "(choose a writable folder with --out or --cache-dir)")
    if isinstance(exc, OSError) and exc.errno is not None and exc.errno in (28, 122):
        return EXIT_FAILED, f"error: {exc.strerror} writing {exc.filename or ''} (free some space)"
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" at {os.path.basename(where.filename)}:{where.lineno}" if where else ""
    return EXIT_INTERNAL, (f"internal error (slidesim {__version__}): {type(exc).__name__}: "
                           f"{exc}{at}; this is a defect of slidesim, please report it with the "
                           f"command and its input ({DEBUG_ENV}=1 shows the traceback)")


def guarded(interrupt_hint=None):
    """Decorator for a click callback: map every exception to its exit code and message.

    ``interrupt_hint(kwargs) -> str`` gives what to tell a user who pressed Ctrl-C (e.g. the
    ``--resume`` command). click's own exits (``ctx.exit``, usage errors) pass through.
    """

    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            as_json = bool(kwargs.get("as_json", False))
            try:
                with command_logging():  # log lines on stderr at the -v/-q level
                    return func(*args, **kwargs)
            except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit):
                raise
            except BrokenPipeError:  # the reader went away (`slidesim check CASE | head`)
                _quiet_broken_pipe()
            except KeyboardInterrupt:
                hint = interrupt_hint(kwargs) if interrupt_hint else ""
                emit_error(as_json, "interrupted" + (f"; {hint}" if hint else ""),
                           EXIT_INTERRUPTED)
            except Exception as exc:  # noqa: BLE001 — the one place every error is classified
                code, message = _classify(exc)
                if code == EXIT_INTERNAL and os.environ.get(DEBUG_ENV):
                    raise
                problems = _case_problems(exc)
                emit_error(as_json, message, code, **({"errors": problems} if problems else {}))

        return wrapper

    return decorate


class SlidesimGroup(click.Group):
    """The command group: click's usage errors keep exit code 2, but print JSON under
    ``--json``; Ctrl-C anywhere exits 130; an error outside a command is an internal error."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        argv = list(sys.argv[1:] if args is None else args)
        as_json = "--json" in argv
        try:
            code = super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
            sys.exit(code if isinstance(code, int) else EXIT_OK)  # ctx.exit(n) returns n here
        except click.ClickException as exc:
            if as_json:
                emit_error(True, exc.format_message(), exc.exit_code)
            exc.show()
            sys.exit(exc.exit_code)
        except (click.Abort, KeyboardInterrupt):
            emit_error(as_json, "interrupted", EXIT_INTERRUPTED)
        except BrokenPipeError:
            _quiet_broken_pipe()
        except Exception as exc:  # noqa: BLE001
            code, message = _classify(exc)
            if code == EXIT_INTERNAL and os.environ.get(DEBUG_ENV):
                raise
            emit_error(as_json, message, code)


class FiniteFloat(click.ParamType):
    """A float flag that must be finite (no nan, no inf) and within optional bounds."""

    name = "number"

    def __init__(self, min=None, max=None, min_open=False, max_open=False):
        self.min, self.max, self.min_open, self.max_open = min, max, min_open, max_open

    def convert(self, value, param, ctx):
        if isinstance(value, float) and math.isfinite(value):
            number = value
        else:
            try:
                number = float(value)
            except (TypeError, ValueError):
                self.fail(f"{value!r} is not a number", param, ctx)
            if not math.isfinite(number):
                self.fail(f"{value!r}: give a finite number (not nan or inf)", param, ctx)
        if self.min is not None and (number < self.min or (self.min_open and number == self.min)):
            self.fail(f"{number:g} must be {'>' if self.min_open else '≥'} {self.min:g}", param, ctx)
        if self.max is not None and (number > self.max or (self.max_open and number == self.max)):
            self.fail(f"{number:g} must be {'<' if self.max_open else '≤'} {self.max:g}", param, ctx)
        return number

    def __repr__(self) -> str:
        return f"FiniteFloat(min={self.min}, max={self.max})"


def cluster_options(unit: str):
    """The ``--scheduler`` and ``--workers`` options of a command that runs one Dask task per
    ``unit`` (``slidesim sweep``: point, ``slidesim ensemble``: member; :mod:`slidesim.cluster`)."""
    scheduler = click.option(
        "--scheduler", default=None, metavar="ADDRESS",
        help="address of a running Dask scheduler (tcp://host:8786); default: a LocalCluster of "
             f"one single-threaded process per CPU; 'synchronous': in this process, one {unit} "
             "at a time")
    workers = click.option(
        "--workers", "n_workers", type=click.IntRange(min=1), default=None,
        help=f"LocalCluster workers (default: the CPU count, at most one per {unit})")

    def decorate(command):
        return scheduler(workers(command))

    return decorate
