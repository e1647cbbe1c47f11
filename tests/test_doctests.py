"""The examples in the docstrings run (STYLE 12: examples and docs execute): each module below
has at least one, and every one gives the output it shows. The list is explicit rather than
``--doctest-modules`` over the package, which would import every module, the numba kernels and
the optional extras included, to find the few that have examples."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = (
    "slidesim.errors",
    "slidesim.case.cache_key",
    "slidesim.case.loader",
    "slidesim.case.problems",
    "slidesim.loads.base",
    "slidesim.loads.triggers",
)
"""Modules whose examples need neither the engine nor the result file's libraries."""

ENGINE_MODULES = (
    "slidesim.simulation",
)
"""Modules whose examples step a simulation (numba kernels)."""


@pytest.mark.parametrize("name", MODULES + ENGINE_MODULES)
def test_the_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, report=True)
    assert result.attempted > 0, f"{name} has no example: remove it from MODULES"
    assert result.failed == 0, f"{result.failed} example(s) of {name} failed (output above)"


def test_the_examples_run_without_the_engine():
    """The case layer's and the loads' examples need neither numba nor the figures' and result
    file's libraries (as ``slidesim check`` does not)."""
    import subprocess
    import sys

    code = ("import doctest, importlib, sys\n"
            f"for name in {MODULES!r}:\n"
            "    assert doctest.testmod(importlib.import_module(name)).failed == 0, name\n"
            "print(sorted(m for m in ('numba', 'h5py', 'matplotlib', 'dask') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
