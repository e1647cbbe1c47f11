"""A run's outputs: ``result.h5``, ``summary.json``, ``figures/`` and ``vtk/``, also for a run
that diverged."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from slidesim import __version__
from slidesim.io.atomic import write_text
from slidesim.io.finite_json import finite
from slidesim.report.summary import build_summary
from slidesim.run.recorder import Recorder
from slidesim.run.scene import RunResult, RunScene

RESULT_NAME = "result.h5"
SUMMARY_NAME = "summary.json"


def _write_diverged_outputs(scene: RunScene, recorder: "Recorder", out: Path, wall: float,
                            steps_done: int, vtk: bool, figures: bool, extra: dict) -> None:
    """The outputs of a diverged run, as far as they can be made: the figures and the VTK
    series of a run gone to NaN may fail, its summary.json (status "diverged", the diagnosis
    under "error") is written whatever happens, so the divergence is what the user sees."""
    try:
        _write_outputs(scene, recorder, out, "diverged", wall, steps_done, vtk, figures, extra)
        return
    except Exception as exc:  # noqa: BLE001 — secondary to the divergence, reported with it
        outputs_error = f"{type(exc).__name__}: {exc}"
    try:
        _write_outputs(scene, recorder, out, "diverged", wall, steps_done, False, False,
                       {**extra, "outputs_error": outputs_error})
    except Exception as exc:  # noqa: BLE001
        summary = finite({"status": "diverged", "n_steps": steps_done, "wall_time_s": wall,
                           "case": scene.case_path or None, "result_file": None,
                           "figures": [], "vtk": None, **extra,
                           "outputs_error": f"{outputs_error}; then {type(exc).__name__}: {exc}"})
        write_text(out / SUMMARY_NAME, json.dumps(summary, indent=2, allow_nan=False,
                                                   ensure_ascii=False))


def _planned_paths(out: Path, vtk: bool, figures: bool) -> tuple[list[Path], Path | None]:
    """The figures (``figures/``, PNGs first) and the VTK series (``vtk/result.pvd``) a run
    writes into ``out``: [] and None for those turned off."""
    fig_paths: list[Path] = []
    if figures:
        from slidesim.io.run_figures import figure_paths

        fig_paths = figure_paths(out / "figures")
    vtk_path = None
    if vtk:
        from slidesim.io.vtk import series_path

        vtk_path = series_path(out / "vtk")
    return fig_paths, vtk_path


def _same_paths(written: list[Path], planned: list[Path], what: str) -> None:
    """Refuse outputs other than those result.h5 lists (a defect of the planning, never
    silent)."""
    if list(written) != list(planned):
        raise RuntimeError(f"the {what} written ({', '.join(map(str, written))}) are not those "
                           f"listed in result.h5 ({', '.join(map(str, planned))})")


def _write_outputs(scene: RunScene, recorder: Recorder, out: Path, status: str, wall: float,
                   steps_done: int, vtk: bool, figures: bool, extra: dict) -> RunResult:
    from slidesim.io.hdf5 import write_result

    sim = scene.sim
    data = recorder.datasets(scene)
    # static data of the disks at the start (removed disks keep their row)
    data.update(recorder.static)
    data["disks/domain_names"] = np.array(scene.domain_names, dtype=object)
    data["section/line_names"] = np.array(list(scene.lines), dtype=object)
    data["section/line_roles"] = np.array([role for role, _ in scene.lines.values()], dtype=object)
    for name, (_, pts) in scene.lines.items():
        data[f"section/lines/{name}"] = np.asarray(pts, float)
    summary = build_summary(scene, data, status, wall, steps_done)
    summary.update(finite(extra))
    result_path = out / RESULT_NAME
    summary["result_file"] = str(result_path)
    # figures and VTK are drawn from result.h5, which lists them: their paths are known first,
    # so the file is written once, complete
    fig_paths, vtk_path = _planned_paths(out, vtk, figures)
    summary["figures"] = [str(p) for p in fig_paths]
    summary["vtk"] = None if vtk_path is None else str(vtk_path)
    attrs = {"slidesim_version": __version__, "case_text": scene.case_text,
             "case_path": scene.case_path, "dt_s": sim.dt, "status": status,
             "description": "slidesim landslide run: frames, per-step series, line resultants",
             "summary_json": json.dumps(summary, allow_nan=False)}
    write_result(result_path, data, attrs)
    if figures:
        from slidesim.io.run_figures import make_figures

        _same_paths(make_figures(result_path, out / "figures"), fig_paths, "figures")
    if vtk:
        from slidesim.io.vtk import export_vtk

        _same_paths([export_vtk(result_path, out / "vtk")], [vtk_path], "VTK series")
    write_text(out / SUMMARY_NAME, json.dumps(summary, indent=2, allow_nan=False,
                                               ensure_ascii=False))
    return RunResult(out, result_path, summary, status, fig_paths, vtk_path)
