"""A small writer (and reader) of VTK XML unstructured grids (``.vtu``) and collections (``.pvd``).

Why our own: meshio writes no field data, and the ParaView series needs string field data
(``layer_names``, ``line_names``) and the ``TimeValue`` ParaView reads. The format is VTK's
XML file format, version 0.1: numeric arrays inline as base64 ``binary`` (a UInt32 byte count,
then the little-endian values, encoded together, no compression), string arrays in ``ascii``
as their UTF-8 bytes (signed, each string ended by 0), as ``vtkXMLWriter`` writes them.

:func:`read_vtu` reads back what :func:`write_vtu` writes (for tests and quick checks); use
ParaView or VTK for anything else.
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

VERTEX, LINE, POLY_LINE = 1, 3, 4
"""VTK cell type ids used here."""

_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32",
          np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32",
          np.dtype(np.uint8): "UInt8", np.dtype(np.int8): "Int8"}
_DTYPES = {v: k for k, v in _TYPES.items()}


def _numeric(values) -> np.ndarray:
    arr = np.asarray(values)
    if arr.dtype == bool:
        arr = arr.astype(np.uint8)
    elif arr.dtype.kind in "iu" and arr.dtype not in _TYPES:
        arr = arr.astype(np.int64)
    elif arr.dtype.kind == "f" and arr.dtype not in _TYPES:
        arr = arr.astype(np.float64)
    return np.ascontiguousarray(arr.astype(arr.dtype.newbyteorder("<"), copy=False))


def _data_array(name: str, values, tag: str = "DataArray") -> str:
    if isinstance(values, (list, tuple)) and all(isinstance(v, str) for v in values):
        codes = []
        for text in values:
            codes += list(np.frombuffer(text.encode("utf-8"), np.int8)) + [0]
        return (f'<Array type="String" Name={quoteattr(name)} NumberOfTuples="{len(values)}" '
                f'format="ascii">{" ".join(str(int(c)) for c in codes)}</Array>')
    arr = _numeric(values)
    comps = arr.shape[1] if arr.ndim == 2 else 1
    raw = arr.tobytes()
    payload = base64.b64encode(np.uint32(len(raw)).tobytes() + raw).decode("ascii")
    return (f'<{tag} type="{_TYPES[arr.dtype]}" Name={quoteattr(name)} '
            f'NumberOfComponents="{comps}" NumberOfTuples="{len(arr)}" format="binary">{payload}</{tag}>')


def write_vtu(path: str | Path, points, cells: list[tuple[int, np.ndarray]],
              point_data: dict | None = None, cell_data: dict | None = None,
              field_data: dict | None = None) -> None:
    """Write an unstructured grid to ``path`` (the caller makes it atomic).

    points: (m, 3) m; cells: (VTK cell type, connectivity) blocks, connectivity (k, p) for
    fixed-size cells or a list of index arrays for poly lines; point_data: name → (m,) or
    (m, c); cell_data: name → values over all cells in block order; field_data: name → a list
    of strings or a numeric array (e.g. ``TimeValue``: [t]).
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    conn, offsets, types = [], [], []
    end = 0
    for cell_type, block in cells:
        for cell in block:
            cell = np.asarray(cell, np.int64).ravel()
            conn.append(cell)
            end += len(cell)
            offsets.append(end)
            types.append(cell_type)
    connectivity = np.concatenate(conn) if conn else np.zeros(0, np.int64)
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian" '
             'header_type="UInt32">', "<UnstructuredGrid>"]
    if field_data:
        parts.append("<FieldData>")
        parts += [_data_array(k, v if isinstance(v, (list, tuple)) else np.atleast_1d(v))
                  for k, v in field_data.items()]
        parts.append("</FieldData>")
    parts.append(f'<Piece NumberOfPoints="{len(pts)}" NumberOfCells="{len(types)}">')
    for tag, data in (("PointData", point_data), ("CellData", cell_data)):
        parts.append(f"<{tag}>")
        parts += [_data_array(k, v) for k, v in (data or {}).items()]
        parts.append(f"</{tag}>")
    parts += ["<Points>", _data_array("Points", pts), "</Points>", "<Cells>",
              _data_array("connectivity", connectivity),
              _data_array("offsets", np.asarray(offsets, np.int64)),
              _data_array("types", np.asarray(types, np.uint8)), "</Cells>",
              "</Piece>", "</UnstructuredGrid>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(parts), encoding="utf-8")


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ``.pvd`` collection of (time s, file name) entries."""
    body = "\n".join(f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(f)}/>'
                     for t, f in entries)
    return ('<?xml version="1.0"?>\n'
            '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            "  <Collection>\n" + body + "\n  </Collection>\n</VTKFile>\n")


def _read_array(el) -> np.ndarray | list[str]:
    if el.get("type") == "String":
        codes = np.array(el.text.split(), np.int64).astype(np.int8).tobytes()
        return [s.decode("utf-8") for s in codes.split(b"\0")[:-1]]
    raw = base64.b64decode(el.text.strip())
    n = int(np.frombuffer(raw[:4], np.uint32)[0])
    arr = np.frombuffer(raw[4:4 + n], _DTYPES[el.get("type")].newbyteorder("<"))
    comps = int(el.get("NumberOfComponents", "1"))
    return arr.reshape(-1, comps) if comps > 1 else arr


def read_vtu(path: str | Path) -> dict:
    """What :func:`write_vtu` wrote: ``points``, ``connectivity``, ``offsets``, ``types``,
    ``point_data``, ``cell_data``, ``field_data``."""
    root = ET.parse(path).getroot()
    grid = root.find("UnstructuredGrid")
    piece = grid.find("Piece")
    out = {"field_data": {a.get("Name"): _read_array(a) for a in grid.find("FieldData") or []},
           "point_data": {a.get("Name"): _read_array(a) for a in piece.find("PointData")},
           "cell_data": {a.get("Name"): _read_array(a) for a in piece.find("CellData")},
           "points": _read_array(piece.find("Points")[0]).reshape(-1, 3)}
    for a in piece.find("Cells"):
        out[a.get("Name")] = _read_array(a)
    return out
