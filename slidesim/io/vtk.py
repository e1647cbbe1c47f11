"""VTK time series for ParaView from a result file (meshio): ``result.pvd`` + one ``.vtu`` per frame.

Each ``frame_NNNNN.vtu`` holds the disks present in that frame as points (z = 0) with point data
``radius`` (m), ``velocity`` (m/s, 3 components, z = 0), ``speed`` (m/s), ``layer`` (domain index),
``displacement`` (m), ``submerged`` and ``weakened`` (0/1), ``disk_id``; vertex cells for the
disks and line cells for the contacts carrying a normal force, with cell data
``normal_force`` (N; 0 on the vertex cells) and ``bonded`` (0/1). Contacts with a line end at
the contact point on the line, added as extra points (radius 0). ``section.vtu`` holds the
section's lines as polylines with cell data ``line_index`` (into the field data ``line_names``).

In ParaView: open ``result.pvd``, apply *Glyph* (sphere or 2D glyph, scale by ``radius``, factor
2) to see the disks, and colour the lines by ``normal_force``.
"""

from __future__ import annotations

import re
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

FRAME_NAME = re.compile(r"frame_\d{5,}\.vtu")
"""Names of the frame files this module writes (and may remove when stale)."""


def _frame_mesh(res, k: int):
    import meshio

    pos = res["frames/position"][k]
    alive = np.all(np.isfinite(pos), axis=1)
    ids = np.flatnonzero(alive)
    index_of = np.full(len(pos), -1, np.int64)
    index_of[ids] = np.arange(len(ids))
    n = len(ids)
    off = res["frames/contact_offset"]
    sl = slice(int(off[k]), int(off[k + 1]))
    ci = res["frames/contact_disk"][sl].astype(np.int64)
    cj = res["frames/contact_other"][sl].astype(np.int64)
    end = res["frames/contact_end"][sl]
    fn = res["frames/contact_normal_force"][sl]
    bonded = res["frames/contact_bonded"][sl]
    ok = index_of[ci] >= 0
    ok &= (cj < 0) | (index_of[np.maximum(cj, 0)] >= 0)
    ci, cj, end, fn, bonded = ci[ok], cj[ok], end[ok], fn[ok], bonded[ok]
    on_line = cj < 0
    n_extra = int(on_line.sum())
    points = np.zeros((n + n_extra, 3))
    points[:n, :2] = pos[ids]
    points[n:, :2] = end[on_line]
    second = np.empty(len(ci), np.int64)
    second[~on_line] = index_of[cj[~on_line]]
    second[on_line] = n + np.arange(n_extra)
    lines = np.column_stack([index_of[ci], second])

    def per_point(values, fill=0.0):
        values = np.asarray(values)
        out = np.full((n + n_extra,) + values.shape[1:], fill, dtype=float)
        out[:n] = values[ids]
        return out

    vel = res["frames/velocity"][k]
    velocity = np.zeros((n + n_extra, 3))
    velocity[:n, :2] = vel[ids]
    point_data = {
        "radius": per_point(res["disks/radius"]),
        "velocity": velocity,
        "speed": np.linalg.norm(velocity, axis=1),
        "layer": per_point(res["disks/domain"], -1),
        "displacement": per_point(res["frames/displacement"][k]),
        "submerged": per_point(res["frames/submerged"][k]),
        "weakened": per_point(res["frames/weakened"][k]),
        "disk_id": per_point(np.arange(len(pos)), -1),
    }
    cells = [("vertex", np.arange(n, dtype=np.int64)[:, None])]
    cell_force = [np.zeros(n)]
    cell_bonded = [np.zeros(n)]
    if len(lines):
        cells.append(("line", lines))
        cell_force.append(np.asarray(fn, float))
        cell_bonded.append(np.asarray(bonded, float))
    return meshio.Mesh(points, cells, point_data=point_data,
                       cell_data={"normal_force": cell_force, "bonded": cell_bonded})


def _section_mesh(res):
    import meshio

    names = res.line_names
    points, cells, index = [], [], []
    start = 0
    for li, name in enumerate(names):
        pts = np.asarray(res[f"section/lines/{name}"], float)
        points.append(np.column_stack([pts, np.zeros(len(pts))]))
        seg = np.column_stack([np.arange(len(pts) - 1), np.arange(1, len(pts))]) + start
        cells.append(seg)
        index.append(np.full(len(seg), li, float))
        start += len(pts)
    if not points:
        return meshio.Mesh(np.zeros((0, 3)), [])
    mesh = meshio.Mesh(np.vstack(points), [("line", np.vstack(cells))],
                       cell_data={"line_index": [np.concatenate(index)]})
    return mesh


def export_vtk(result_path, out_dir, every: int = 1) -> Path:
    """Write ``out_dir/result.pvd``, ``frame_NNNNN.vtu`` (every ``every``-th frame) and
    ``section.vtu`` from a ``result.h5``; returns the .pvd path.

    Each file is written atomically (:mod:`slidesim.io.atomic`); ``frame_NNNNN.vtu`` files of
    an earlier export into the same folder that this one does not write are removed, so the
    folder holds one series.
    """
    import meshio

    from slidesim.io.atomic import atomic_path, write_text
    from slidesim.io.hdf5 import read_result

    res = result_path if hasattr(result_path, "data") else read_result(result_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = res["frames/time"]
    entries = []
    for k in range(0, len(times), max(1, every)):
        name = f"frame_{k:05d}.vtu"
        with atomic_path(out / name) as tmp:
            meshio.write(tmp, _frame_mesh(res, k), file_format="vtu", binary=True)
        entries.append((float(times[k]), name))
    written = {name for _, name in entries}
    for stale in out.glob("frame_*.vtu"):
        if stale.name not in written and FRAME_NAME.fullmatch(stale.name):
            stale.unlink()
    with atomic_path(out / "section.vtu") as tmp:
        meshio.write(tmp, _section_mesh(res), file_format="vtu", binary=True)
    pvd = out / "result.pvd"
    body = "\n".join(f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(f)}/>'
                     for t, f in entries)
    write_text(pvd, '<?xml version="1.0"?>\n'
               '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
               "  <Collection>\n" + body + "\n  </Collection>\n</VTKFile>\n")
    return pvd
