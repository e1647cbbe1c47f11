"""One way to write a file: all of it or nothing, never through a planted link.

:func:`atomic_path` yields a fresh temporary path in the target's own folder, made by
:func:`tempfile.mkstemp` (``O_CREAT | O_EXCL``, a random name: a symlink planted at a
predictable name such as ``summary.json.tmp`` is never followed). The caller writes the file
there by name (h5py, matplotlib, meshio, numpy); on success the data are flushed to disk
(``fsync``), the permissions set to 0o644 less the umask (mkstemp makes 0o600) and the file
moved onto the target with :func:`os.replace` (atomic on POSIX: a reader sees the old file or
the new one, never half of it). On any error, Ctrl-C included, the temporary file is removed
and the old target is left as it was.

Temporary names are ``.<target name>.<random>.tmp``, hidden, in the target's folder.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

FILE_MODE = 0o644
"""Permissions of a written file before the umask (ordinary, shared like any output)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable too (best effort: some file systems refuse a folder fsync)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(target: str | Path, mode: int = FILE_MODE) -> Iterator[Path]:
    """Context manager: a temporary path to write, moved onto ``target`` on success.

    The folder of ``target`` must exist. ``mode``: permissions before the umask.
    """
    target = Path(target)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        _fsync(tmp)
        os.chmod(tmp, mode & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(target.parent)


def write_bytes(target: str | Path, data: bytes, mode: int = FILE_MODE) -> Path:
    """Write ``data`` to ``target`` atomically (see :func:`atomic_path`), through the file
    descriptor mkstemp opened (the temporary name is never reopened)."""
    target = Path(target)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    tmp = Path(name)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(target.parent)
    return target


def write_text(target: str | Path, text: str, mode: int = FILE_MODE) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically (see :func:`atomic_path`)."""
    return write_bytes(target, text.encode("utf-8"), mode)
