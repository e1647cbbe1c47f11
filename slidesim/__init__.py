"""slidesim: landslides from geological cross-sections with Non-Smooth Contact Dynamics.

The public API for building and running a scene in code lives in :mod:`slidesim.simulation`.
"""

import hashlib as _hashlib
import os as _os
import sys as _sys
from pathlib import Path as _Path

__version__ = "0.1.0"


def _kernel_cache_dir() -> None:
    """Put numba's on-disk cache of the kernels in a folder named by the package's sources.

    numba's ``cache=True`` keys a function's cache on its own file only. A kernel that inlines or
    calls a kernel of another file keeps its stale compiled copy when only that other file
    changes, and the next call can crash the interpreter instead of raising. A folder per hash of
    every source file of the package (under ``$XDG_CACHE_HOME/slidesim/numba``, default
    ``~/.cache``) makes any change a fresh cache. A ``NUMBA_CACHE_DIR`` set by the user wins; an
    unwritable cache folder leaves numba's default (beside the sources).
    """
    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    root = _Path(__file__).resolve().parent
    digest = _hashlib.sha256(__version__.encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache")
    folder = base / "slidesim" / "numba" / digest.hexdigest()[:16]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return
    if "numba" in _sys.modules:  # numba read its configuration already
        _sys.modules["numba"].config.CACHE_DIR = str(folder)
    else:
        _os.environ["NUMBA_CACHE_DIR"] = str(folder)


_kernel_cache_dir()
