"""Exceptions users see: each says what went wrong and how to fix it."""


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
