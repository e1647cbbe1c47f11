"""How ``slidesim`` commands report progress: the standard :mod:`logging` module.

The library logs to the ``slidesim`` logger (and its children, one per module) and never prints;
only the command line installs a handler. Levels (docs/cli.md, "Verbosity"):

- INFO (default): progress and information lines (preparation stages, sweep points);
- ``-q/--quiet``: WARNING, so only warnings and errors (and the command's own output);
- ``-v/--verbose``: DEBUG, adding solver settings, cache hits and misses and timings.

Log lines go to stderr, so ``--json`` keeps stdout to one JSON object. Python warnings raised
while a command runs (e.g. a solver that did not converge) become ``warning:`` log lines.
"""

from __future__ import annotations

import contextlib
import logging
import warnings

import click

LOGGER_NAME = "slidesim"
DEFAULT_LEVEL = logging.INFO
LEVEL_KEY = "slidesim.log_level"
"""Where -v/-q leave the level in click's ``ctx.meta`` (shared by the group and its command)."""

_PREFIX = {logging.WARNING: "warning: ", logging.ERROR: "error: ", logging.CRITICAL: "error: "}


class _EchoHandler(logging.Handler):
    """Writes each record to the current stderr with ``click.echo`` (found at each record, so
    that click's test runner, which swaps the streams, sees the lines)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            click.echo(self.format(record), err=True)
        except Exception:  # noqa: BLE001 — logging's own contract: a handler never raises
            self.handleError(record)


class _Formatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        if record.levelno <= logging.DEBUG:  # the module: slidesim.scene.prepare → scene.prepare
            return f"debug [{record.name.removeprefix(LOGGER_NAME + '.')}]: {record.getMessage()}"
        return _PREFIX.get(record.levelno, "") + record.getMessage()


def requested_level() -> int:
    """The level -v/-q asked for in the current click context (INFO if neither)."""
    ctx = click.get_current_context(silent=True)
    return DEFAULT_LEVEL if ctx is None else ctx.meta.get(LEVEL_KEY, DEFAULT_LEVEL)


@contextlib.contextmanager
def command_logging(level: int | None = None):
    """For the time of one command: the ``slidesim`` logger at ``level`` (default: what -v/-q
    asked for) with one stderr handler, and Python warnings as ``warning: ...`` log lines (not
    Python's ``file:line: Category: ...`` with the source line under it). The logger is left as
    it was found, so a command run in-process (tests, notebooks) changes nothing after it."""
    level = requested_level() if level is None else level
    logger = logging.getLogger(LOGGER_NAME)
    handler = _EchoHandler()
    handler.setFormatter(_Formatter())
    previous = logger.level
    logger.addHandler(handler)
    logger.setLevel(level)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _log_warning
            yield logger
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)


def shows_progress() -> bool:
    """Whether progress lines and bars are wanted (not ``-q``)."""
    return logging.getLogger(LOGGER_NAME).isEnabledFor(logging.INFO)


def _log_warning(message, category, filename, lineno, file=None, line=None) -> None:
    logging.getLogger(LOGGER_NAME).warning("%s", message)


def _verbosity_callback(level: int):
    def callback(ctx: click.Context, param: click.Parameter, value: bool) -> None:
        if value:
            ctx.meta[LEVEL_KEY] = level

    return callback


def verbosity_options(command):
    """Add ``-v/--verbose`` and ``-q/--quiet`` to a click command or group (the last one given
    wins, so ``slidesim -q run -v CASE`` is verbose)."""
    quiet = click.option("-q", "--quiet", is_flag=True, expose_value=False,
                         callback=_verbosity_callback(logging.WARNING),
                         help="Only warnings and errors on stderr (no progress or info lines).")
    verbose = click.option("-v", "--verbose", is_flag=True, expose_value=False,
                           callback=_verbosity_callback(logging.DEBUG),
                           help="Also debug lines on stderr: solver settings, cache, timings.")
    if isinstance(command, click.Command):  # an existing command: params are appended in order
        return quiet(verbose(command))
    return verbose(quiet(command))  # a function: click reverses the decorators' order
