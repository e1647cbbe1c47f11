"""Folders slidesim writes into: checked before any work, one writer at a time, and what a run
owns in them.

- :func:`require_writable`: create the folder and a temporary file in it, or raise
  :class:`~slidesim.errors.InputError` naming the folder and the fix — before a preparation or
  a simulation has spent its time.
- :func:`exclusive` / :func:`waiting_lock`: a lock file (``filelock``, an advisory ``flock``
  released by the system when the process ends, so a killed run leaves no stale lock). An
  output folder takes :func:`exclusive` (a second run into it fails at once); a cache entry
  takes :func:`waiting_lock` (a second preparation of the same scene waits, then loads it).
- :func:`run_files` / :func:`remove_run`: the files a run wrote into its output folder, found by
  their names (``result.h5``, ``summary.json``, the checkpoint, ``figures/*.png`` of the run,
  ``vtk/`` series), and their removal for ``--overwrite``; nothing else in the folder is
  touched.
- :func:`claim_run_folder`: all of the above for ``slidesim run``'s ``--out``.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path
from typing import Callable, Iterator

from slidesim.errors import InputError

LOCK_NAME = ".slidesim.lock"
"""Lock file of an output folder."""

RUN_FILES = ("result.h5", "summary.json", "checkpoint.npz", "checkpoint.pkl")
"""Files of a run at the top of its output folder (checkpoint.pkl: the old, pickled format)."""


def _reason(exc: OSError) -> str:
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if exc.errno == errno.EROFS:
        return "read-only file system"
    if exc.errno == errno.ENOSPC:
        return "no space left"
    return exc.strerror or type(exc).__name__


def require_writable(folder: str | Path, what: str, fix: str) -> Path:
    """Create ``folder`` (and its parents) and check a file can be made in it.

    ``what``: what the folder is for ("the output folder (--out)"); ``fix``: what to do
    instead. Raises :class:`InputError` with both if the folder cannot be written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{what} {folder} is a file, not a folder: {fix}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".slidesim-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{what} {folder} cannot be written ({_reason(exc)}): {fix}") from None
    return folder


def _lock(path: Path):
    from filelock import FileLock

    return FileLock(path)


@contextlib.contextmanager
def exclusive(folder: str | Path, busy_message: str) -> Iterator[Path]:
    """Hold ``folder``'s lock for the block; if another process holds it, raise
    :class:`InputError` at once with ``busy_message``."""
    from filelock import Timeout

    lock = _lock(Path(folder) / LOCK_NAME)
    try:
        lock.acquire(timeout=0)
    except Timeout:
        raise InputError(busy_message) from None
    try:
        yield Path(folder)
    finally:
        lock.release()


@contextlib.contextmanager
def waiting_lock(path: str | Path, on_wait: Callable[[], None] | None = None) -> Iterator[None]:
    """Hold the lock file ``path`` for the block, waiting for another holder to finish;
    ``on_wait()`` is called once if the lock is busy (to tell the user why nothing moves)."""
    from filelock import Timeout

    lock = _lock(Path(path))
    try:
        lock.acquire(timeout=0)
    except Timeout:
        if on_wait is not None:
            on_wait()
        lock.acquire()
    try:
        yield
    finally:
        lock.release()


def run_files(folder: str | Path) -> list[Path]:
    """The files of a slidesim run in ``folder`` (see the module docstring), existing ones."""
    folder = Path(folder)
    found = [folder / name for name in RUN_FILES if (folder / name).is_file()]
    from slidesim.io.run_figures import figure_files  # every figure in every format
    from slidesim.io.vtk import FIXED_FILES, FRAME_NAME  # every series, its frames, the script

    found += [folder / "figures" / name for name in figure_files()
              if (folder / "figures" / name).is_file()]
    vtk = folder / "vtk"
    if (vtk / "result.pvd").is_file():  # a series of the run, not a user's own vtk/ folder
        found += [vtk / name for name in FIXED_FILES if (vtk / name).is_file()]
        found += sorted(p for p in vtk.glob("*.vtu") if FRAME_NAME.fullmatch(p.name))
    return found


def holds_run(folder: str | Path) -> list[str]:
    """Names of the top-level run files in ``folder`` (empty: it holds no run)."""
    folder = Path(folder)
    names = [name for name in RUN_FILES if (folder / name).is_file()]
    if (folder / "vtk" / "result.pvd").is_file():
        names.append("vtk/result.pvd")
    return names


def remove_run(folder: str | Path) -> list[Path]:
    """Remove the run's files from ``folder`` (:func:`run_files`), then ``figures/`` and
    ``vtk/`` if that left them empty. Returns what was removed."""
    folder = Path(folder)
    removed = run_files(folder)
    for path in removed:
        path.unlink(missing_ok=True)
    for sub in ("figures", "vtk"):
        with contextlib.suppress(OSError):  # not empty (a user's file) or absent: keep it
            (folder / sub).rmdir()
    return removed


@contextlib.contextmanager
def claim_run_folder(folder: str | Path, resume: bool = False,
                     overwrite: bool = False) -> Iterator[Path]:
    """The output folder of a run, claimed for the block: created and checked writable, locked
    (a second run into it raises :class:`InputError` at once) and, unless ``resume``, holding
    no earlier run — with ``overwrite`` that run's files are removed (:func:`remove_run`),
    without it the folder is refused."""
    folder = Path(folder)
    if resume and overwrite:
        raise InputError("--resume continues the run in --out and --overwrite replaces it: "
                         "give one of them")
    require_writable(folder, "the output folder (--out)",
                     "choose a writable folder with --out, or fix its permissions")
    busy = (f"{folder} is in use by another slidesim run (it holds the lock "
            f"{folder / LOCK_NAME}): wait for that run to end, or choose another --out")
    with exclusive(folder, busy):
        if not resume:
            found = holds_run(folder)
            if found and not overwrite:
                raise InputError(
                    f"{folder} holds a run already ({', '.join(found)}): give --overwrite to "
                    "replace it, --resume to continue it, or choose another --out")
            if found:
                remove_run(folder)
        yield folder
