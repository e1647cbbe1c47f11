"""docs/notebooks/jiufengershan.ipynb executes (on the tiny stand-in case, SLIDESIM_NOTEBOOK_QUICK=1)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "notebooks" / "jiufengershan.ipynb"


def test_notebook_executes(monkeypatch):
    nbformat = pytest.importorskip("nbformat", reason="nbformat is not installed (pip install -e '.[test]')")
    nbclient = pytest.importorskip("nbclient", reason="nbclient is not installed (pip install -e '.[test]')")
    pytest.importorskip("ipykernel", reason="ipykernel is not installed (pip install -e '.[test]')")
    monkeypatch.setenv("SLIDESIM_NOTEBOOK_QUICK", "1")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()
    outputs = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                      for o in c.get("outputs", []))
    assert "critical water height, DEM" in outputs
    assert "disks," in outputs
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # fig. 5.11 inline (no Agg backend) and the run's snapshots


def test_committed_notebook_shows_the_quick_case():
    """The notebook is committed with the outputs of the bundled quick case, figures included."""
    nbformat = pytest.importorskip("nbformat", reason="nbformat is not installed")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("outputs") for c in code), "a code cell was committed without its output"
    text = "".join(o.get("text", "") for c in code for o in c["outputs"])
    assert "1953 disks" in text or "1 953 disks" in text  # the quick case, not the stand-in
    assert any("image/png" in o.get("data", {}) for c in code for o in c["outputs"])
