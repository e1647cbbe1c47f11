"""A run's outputs: result.h5 written once, listing the figures and the VTK series drawn from it."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "io"))

from tiny import tiny_scene  # noqa: E402

from slidesim.io import hdf5  # noqa: E402
from slidesim.io.run_figures import figure_paths, make_figures  # noqa: E402
from slidesim.run import run_scene  # noqa: E402


@pytest.mark.parametrize("vtk, figures", [(True, True), (False, True), (True, False),
                                          (False, False)])
def test_result_is_written_once_and_lists_its_figures_and_vtk(tmp_path, monkeypatch, vtk,
                                                              figures):
    written = []
    real = hdf5.write_result

    def counting(path, datasets, attrs):
        written.append(Path(path))
        return real(path, datasets, attrs)

    monkeypatch.setattr(hdf5, "write_result", counting)
    run = run_scene(tiny_scene(duration=0.2), tmp_path, vtk=vtk, progress=False,
                    figures=figures)
    assert written == [tmp_path / "result.h5"]
    stored = json.loads(hdf5.read_result(run.result_path).attrs["summary_json"])
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    for summary in (stored, on_disk):
        assert summary["figures"] == [str(p) for p in run.figures]
        assert summary["vtk"] == (str(run.vtk_path) if vtk else None)
    assert (len(run.figures) > 0) == figures
    assert all(p.is_file() for p in run.figures)
    assert run.figures == (figure_paths(tmp_path / "figures") if figures else [])
    if vtk:
        assert run.vtk_path == tmp_path / "vtk" / "result.pvd" and run.vtk_path.is_file()


def test_figure_paths_are_those_make_figures_writes(tmp_path):
    run = run_scene(tiny_scene(duration=0.2), tmp_path / "run", vtk=False, progress=False,
                    figures=False)
    for only, formats in ((None, ("png", "pdf")), (["energy", "snapshots"], ("svg", "png")),
                          (["deposit_profile"], ("pdf",))):
        out = tmp_path / "-".join(only or ["all"])
        assert make_figures(run.result_path, out, only, formats) == \
            figure_paths(out, only, formats)
    with pytest.raises(ValueError, match="unknown figure"):
        figure_paths(tmp_path, ["no_such_figure"])
