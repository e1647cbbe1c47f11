"""ParaView series from a result file: disks, contacts (force chains), bond breaks, water table.

:func:`export_vtk` writes into one folder, for every exported frame k (time in the .pvd and as
``TimeValue`` field data):

- ``frame_k.vtu`` (series ``result.pvd``): the disks present, as points (z = 0) with vertex
  cells and point data ``radius`` (m), ``rotation`` (rad, counter-clockwise), ``velocity``
  (m/s, 3 components), ``speed`` (m/s), ``spin`` (rad/s), ``displacement`` (m, the vector from
  the reference position, 3 components), ``displacement_distance`` (m), ``layer`` (index into
  the field data ``layer_names``), the output masks (0/1: ``submerged``, ``weakened`` and any
  other of the file's) and ``disk_id``; field data
  ``layer_names``, ``water_level`` (m), ``bonds_broken`` (since the previous exported frame)
  and ``bonds_broken_total``;
- ``contacts_k.vtu`` (``contacts.pvd``): one line cell per contact carrying a force or an
  intact bond, from the centre of disk i to the centre of disk j or the contact point on the
  line, with cell data ``normal_force`` (N, > 0 compression, < 0 a bond in tension),
  ``tangential_force`` (N), ``force`` (N, the magnitude), ``bonded`` (0/1), ``on_line`` (0/1),
  ``disk_id``, ``other_id``, and the same forces as point data for the *Tube* filter;
- ``bond_breaks_k.vtu`` (``bond_breaks.pvd``): every bond broken up to that time, as points
  where it broke, with point data ``time`` (s), ``recent`` (1: since the previous exported
  frame), ``disk_id``, ``other_id`` (−1: a line), ``line`` (index into ``line_names``, −1);
- ``water_table_k.vtu`` (``water_table.pvd``): the water surface as a poly line (none without
  a water table), field data ``water_level``.

``section.vtu`` holds the section's named lines as poly lines, cell data ``line_id`` (into the
field data ``line_names``) and ``role_id`` (into ``line_roles``). ``open_in_paraview.py``
(:mod:`slidesim.io.paraview_script`) opens all of it with disks as circles scaled by radius.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slidesim.io.result_layout import mask_fields
from slidesim.io.vtu import LINE, POLY_LINE, VERTEX, pvd_text, write_vtu

SERIES = {"frame": "result.pvd", "contacts": "contacts.pvd", "bond_breaks": "bond_breaks.pvd",
          "water_table": "water_table.pvd"}
"""File prefix of each per-frame series → its .pvd collection."""

FIXED_FILES = (*SERIES.values(), "section.vtu", "open_in_paraview.py")
"""The export's files that are not per frame (the per-frame ones match :data:`FRAME_NAME`)."""

FRAME_NAME = re.compile(r"(frame|contacts|bond_breaks|water_table)_\d{5,}\.vtu")
"""Names of the per-frame files this module writes (and may remove when stale)."""


@dataclass(frozen=True)
class VtkExport:
    """What :func:`export_vtk_series` wrote: the disks' .pvd, the number of frames in each
    series, and every file."""

    pvd: Path
    frames: int
    files: tuple[Path, ...]


def _xyz(xy) -> np.ndarray:
    xy = np.asarray(xy, float).reshape(-1, 2)
    return np.column_stack([xy, np.zeros(len(xy))])


def _layer_names(res) -> list[str]:
    return [str(s) for s in res["disks/domain_names"]]


def _bond_counts(res, times, k: int, previous: int | None) -> tuple[int, int]:
    """(bonds broken since frame ``previous``, bonds broken up to frame k)."""
    if "events/bond_break_time" not in res:
        return 0, 0
    tb = res["events/bond_break_time"]
    total = int(np.count_nonzero(tb <= times[k]))
    before = 0 if previous is None else int(np.count_nonzero(tb <= times[previous]))
    return total - before, total


def _disks(res, k: int, fields: dict) -> dict:
    pos = res["frames/position"][k]
    ids = np.flatnonzero(np.all(np.isfinite(pos), axis=1))
    ref = res["disks/reference_position"][ids]
    point_data = {
        "radius": res["disks/radius"][ids],
        "rotation": res["frames/rotation"][k][ids],
        "velocity": _xyz(res["frames/velocity"][k][ids]),
        "speed": np.linalg.norm(res["frames/velocity"][k][ids], axis=1),
        "spin": res["frames/spin"][k][ids],
        "displacement": _xyz(pos[ids] - ref),
        "displacement_distance": res["frames/displacement"][k][ids],
        "layer": res["disks/domain"][ids].astype(np.int32),
        **{f.path[len("frames/"):]: res[f.path][k][ids].astype(np.uint8)
           for f in mask_fields("frames") if f.path in res},  # submerged, weakened, ...
        "disk_id": ids.astype(np.int32),
    }
    return {"points": _xyz(pos[ids]), "cells": [(VERTEX, np.arange(len(ids))[:, None])],
            "point_data": point_data, "field_data": fields}


def _contacts(res, k: int, fields: dict) -> dict:
    pos = res["frames/position"][k]
    off = res["frames/contact_offset"]
    sl = slice(int(off[k]), int(off[k + 1]))
    ci = res["frames/contact_disk"][sl].astype(np.int64)
    cj = res["frames/contact_other"][sl].astype(np.int64)
    end = res["frames/contact_end"][sl]
    fn = res["frames/contact_normal_force"][sl].astype(float)
    ft = (res["frames/contact_tangential_force"][sl].astype(float)
          if "frames/contact_tangential_force" in res else np.zeros(len(ci)))
    bonded = res["frames/contact_bonded"][sl].astype(np.uint8)
    alive = np.all(np.isfinite(pos), axis=1)
    ok = alive[ci] & ((cj < 0) | alive[np.maximum(cj, 0)])
    ci, cj, end, fn, ft, bonded = ci[ok], cj[ok], end[ok], fn[ok], ft[ok], bonded[ok]
    m = len(ci)
    points = np.empty((2 * m, 2))
    points[0::2] = pos[ci]
    points[1::2] = np.where((cj >= 0)[:, None], pos[np.maximum(cj, 0)], end)
    magnitude = np.hypot(fn, ft)
    cell_data = {"normal_force": fn, "tangential_force": ft, "force": magnitude,
                 "bonded": bonded, "on_line": (cj < 0).astype(np.uint8),
                 "disk_id": ci.astype(np.int32), "other_id": cj.astype(np.int32)}
    point_data = {name: np.repeat(cell_data[name], 2) for name in
                  ("normal_force", "tangential_force", "force", "bonded")}
    return {"points": _xyz(points), "cells": [(LINE, np.arange(2 * m).reshape(m, 2))],
            "point_data": point_data, "cell_data": cell_data, "field_data": fields}


def _bond_breaks(res, times, k: int, previous: int | None, fields: dict) -> dict:
    if "events/bond_break_time" not in res:
        return {"points": np.zeros((0, 3)), "cells": [], "field_data": fields}
    tb = res["events/bond_break_time"]
    sel = np.flatnonzero(tb <= times[k])
    since = times[previous] if previous is not None else -np.inf
    point_data = {"time": tb[sel], "recent": (tb[sel] > since).astype(np.uint8),
                  "disk_id": res["events/bond_break_disk"][sel].astype(np.int32),
                  "other_id": res["events/bond_break_other"][sel].astype(np.int32),
                  "line": res["events/bond_break_line"][sel].astype(np.int32)}
    return {"points": _xyz(res["events/bond_break_position"][sel]),
            "cells": [(VERTEX, np.arange(len(sel))[:, None])], "point_data": point_data,
            "field_data": fields}


def _water(res, k: int, fields: dict) -> dict:
    surface = (res["frames/water_table"][k] if "frames/water_table" in res
               else np.zeros((0, 2)))
    cells = [(POLY_LINE, [np.arange(len(surface))])] if len(surface) >= 2 else []
    return {"points": _xyz(surface), "cells": cells, "field_data": fields}


def _section(res) -> dict:
    names = res.line_names
    roles = [str(r) for r in res["section/line_roles"]] if "section/line_roles" in res else []
    role_names = sorted(set(roles))
    points, polylines = [], []
    start = 0
    for name in names:
        pts = np.asarray(res[f"section/lines/{name}"], float)
        points.append(pts)
        polylines.append(np.arange(start, start + len(pts)))
        start += len(pts)
    cell_data = {"line_id": np.arange(len(names), dtype=np.int32)}
    if roles:
        cell_data["role_id"] = np.array([role_names.index(r) for r in roles], np.int32)
    field_data = {"line_names": names or [""]}
    if roles:
        field_data["line_roles"] = role_names
    return {"points": _xyz(np.vstack(points) if points else np.zeros((0, 2))),
            "cells": [(POLY_LINE, polylines)] if polylines else [], "cell_data": cell_data
            if polylines else {}, "field_data": field_data}


def export_vtk_series(result_path, out_dir, every: int = 1) -> VtkExport:
    """Write the ParaView series of a ``result.h5`` (module docstring) into ``out_dir``,
    every ``every``-th frame (and always the last); returns what it wrote.

    Each file is written atomically (:mod:`slidesim.io.atomic`); per-frame files of an earlier
    export into the same folder that this one does not write are removed, so the folder holds
    one series.
    """
    from slidesim.io.atomic import atomic_path, write_text
    from slidesim.io.hdf5 import read_result
    from slidesim.io.paraview_script import SCRIPT_NAME, paraview_script

    res = result_path if hasattr(result_path, "data") else read_result(result_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = res["frames/time"]
    picks = list(range(0, len(times), max(1, every)))
    if len(times) and picks[-1] != len(times) - 1:
        picks.append(len(times) - 1)
    layers = _layer_names(res) or [""]
    written: list[Path] = []
    entries: dict[str, list[tuple[float, str]]] = {prefix: [] for prefix in SERIES}

    def write(name: str, mesh: dict) -> None:
        with atomic_path(out / name) as tmp:
            write_vtu(tmp, mesh["points"], mesh["cells"], mesh.get("point_data"),
                      mesh.get("cell_data"), mesh.get("field_data"))
        written.append(out / name)

    previous = None
    for k in picks:
        t = float(times[k])
        broken, total = _bond_counts(res, times, k, previous)
        level = float(res["frames/water_level"][k])
        fields = {"TimeValue": [t], "water_level": [level]}
        meshes = {"frame": _disks(res, k, {**fields, "layer_names": layers,
                                           "bonds_broken": [broken],
                                           "bonds_broken_total": [total]}),
                  "contacts": _contacts(res, k, fields),
                  "bond_breaks": _bond_breaks(res, times, k, previous, fields),
                  "water_table": _water(res, k, fields)}
        for prefix, mesh in meshes.items():
            name = f"{prefix}_{k:05d}.vtu"
            write(name, mesh)
            entries[prefix].append((t, name))
        previous = k
    keep = {p.name for p in written}
    for stale in out.glob("*.vtu"):
        if stale.name not in keep and FRAME_NAME.fullmatch(stale.name):
            stale.unlink()
    write("section.vtu", _section(res))
    for prefix, pvd_name in SERIES.items():
        write_text(out / pvd_name, pvd_text(entries[prefix]))
        written.append(out / pvd_name)
    write_text(out / SCRIPT_NAME, paraview_script(layers, res.line_names))
    written.append(out / SCRIPT_NAME)
    return VtkExport(series_path(out), len(picks), tuple(written))


def series_path(out_dir) -> Path:
    """The disks' ``result.pvd`` that :func:`export_vtk` writes into ``out_dir``, known before
    the export (a run lists it in ``result.h5``, from which the series is made)."""
    return Path(out_dir) / SERIES["frame"]


def export_vtk(result_path, out_dir, every: int = 1) -> Path:
    """:func:`export_vtk_series`, returning the disks' ``result.pvd`` path."""
    return export_vtk_series(result_path, out_dir, every).pvd
