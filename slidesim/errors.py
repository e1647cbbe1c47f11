"""Exceptions users see: each says what went wrong and how to fix it; :func:`did_you_mean`
for the fix of a misspelt name."""

import difflib


class SlidesimError(Exception):
    """Base class of slidesim's errors."""


class InputError(SlidesimError, ValueError):
    """Bad input detected before any work starts (CLI exit code 2)."""


class SolverDivergedError(SlidesimError, RuntimeError):
    """The time stepping diverged (NaN or runaway velocity); CLI exit code 1."""


class SolverNotConvergedError(SlidesimError, RuntimeError):
    """The Gauss–Seidel solver hit max_sweeps and the settings ask to stop on that."""


class RelaxationFailedError(SlidesimError, RuntimeError):
    """The preparation did not reach its relaxation criterion (the message names the one
    missed); CLI exit code 3 unless the case allows it (``run.preparation.allow_unrelaxed``)."""


def did_you_mean(name: str, options: list[str]) -> str:
    """"; did you mean 'x'?" for the closest of ``options`` to ``name``, or "" if none is close.

    >>> did_you_mean("SRR", ["SR", "BF"])
    "; did you mean 'SR'?"
    >>> did_you_mean("toe", ["SR", "BF"])
    ''
    """
    match = difflib.get_close_matches(name, options, n=1, cutoff=0.5)
    return f"; did you mean '{match[0]}'?" if match else ""
