"""The optional extras of pyproject.toml: one per optional feature, and the `test` extra (what
CI installs) holds everything the tests that skip without a package need, so that CI runs them
(the notebook executes, the documentation site builds, GIS and CAD sections are read)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOT_IN_CI = {"vtk": "VTK's own XML reader (tests/io/test_vtk.py), a wheel of 100+ MB: that test "
                    "runs where VTK or ParaView's Python is installed"}


def _extras() -> dict[str, set[str]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    return {name: {re.split(r"[\[<>=!~; ]", req, maxsplit=1)[0].lower() for req in reqs}
            for name, reqs in project["optional-dependencies"].items()}


def test_every_optional_feature_has_its_extra():
    extras = _extras()
    assert extras["dask"] == {"dask"} and extras["gis"] == {"pyogrio"}
    assert extras["cad"] == {"ezdxf"}
    assert extras["docs"] == {"mkdocs", "mkdocs-material", "mkdocs-jupyter"}


def test_the_test_extra_lets_no_test_skip_for_a_missing_package():
    extras = _extras()
    needed = (extras["dask"] | extras["gis"] | extras["cad"] | extras["analysis"]
              | extras["docs"] | {"pytest", "hypothesis", "nbformat", "nbclient", "ipykernel"})
    assert needed <= extras["test"], f"add to the test extra: {sorted(needed - extras['test'])}"
    skipped_on = set()
    for path in (ROOT / "tests").rglob("test_*.py"):
        skipped_on |= set(re.findall(r"importorskip\(\s*\"([\w.]+)\"", path.read_text("utf-8")))
    distribution = {"material": "mkdocs-material", "mkdocs_jupyter": "mkdocs-jupyter",
                    "dask.distributed": "dask", "distributed": "dask"}
    missing = {distribution.get(m, m.split(".")[0]) for m in skipped_on
               if not m.startswith("slidesim")} - extras["test"] - set(NOT_IN_CI)
    assert not missing, f"tests skip without {sorted(missing)}, which the test extra lacks"
