"""The result file of ``slidesim run`` (``result.h5``): writer and reader.

Every dataset the writer may create is declared once in
:func:`slidesim.io.result_layout.fields` with its units, shape and description (STYLE habit
8); the writer copies them into the ``units`` and ``description`` attributes, and
``docs/outputs.md`` is generated from the same registry (:func:`registry_markdown`,
``python -m slidesim.report.summary_keys``). Paths with ``{line}`` are repeated for every named
line of the section. The root carries the case file text, the software version and the format
version.

Every axis is a named dimension (:data:`DIMENSIONS`): the writer makes ``frames/time`` and
``series/time`` HDF5 dimension scales, adds the scales ``disk`` (0 … n−1) and ``xy`` (the labels
x, y) and the netCDF-style dimensions without values (``contact``, ``bond_break`` …) to each
top-level group, and attaches them, so ``xarray.open_dataset(path, group="frames",
engine="h5netcdf")`` gives ``position(time, disk, xy)``. :meth:`Result.to_xarray` and
:meth:`Result.to_dataframe` (:mod:`slidesim.io.result_tables`) do the same from the reader.

The file is written atomically (:mod:`slidesim.io.atomic`), so a reader never sees a
half-written result. Every dataset carries a ``sha256`` attribute, the digest of its values as
written (:func:`dataset_digest`); the reader recomputes it and refuses a file whose data
changed (:class:`CorruptResultError`, naming the dataset).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from slidesim.errors import InputError

from slidesim.io.result_layout import (  # noqa: F401  (the registry, re-exported)
    DIMENSIONS,
    FORMAT_VERSION,
    ROOT_ATTRS,
    Dimension,
    OutputField,
    dimensions_of,
    field_for,
    fields,
    registry_markdown,
)

PURE_DIMENSION = "This is a netCDF dimension but not a netCDF variable."
"""The NAME of a dimension scale without values, as netCDF-4 writes it (h5netcdf reads it as
a dimension without coordinate)."""


class CorruptResultError(InputError):
    """A result file whose data no longer match what was written (a dataset unreadable, or its
    sha256 differs): CLI exit code 2, the dataset named."""


def dataset_digest(values) -> str:
    """sha256 (hex) of a dataset's values as stored: dtype, shape and bytes of a numeric
    array; shape and the UTF-8 text of a string array."""
    arr = np.asarray(values)
    digest = hashlib.sha256()
    if arr.dtype.kind in "OUS":
        items = [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in arr.ravel()]
        digest.update(json.dumps([list(arr.shape), items], ensure_ascii=False).encode("utf-8"))
    else:
        arr = np.ascontiguousarray(arr)
        digest.update(f"{arr.dtype.str}{arr.shape}".encode("ascii"))
        digest.update(arr.tobytes())
    return digest.hexdigest()


def write_result(path: str | Path, datasets: dict[str, Any], attrs: dict[str, Any]) -> Path:
    """Write ``datasets`` (concrete path → array) and root ``attrs`` to ``path`` atomically.

    Every dataset must be in :func:`fields` (its units and description are attached, and the
    ``sha256`` of its values, :func:`dataset_digest`); strings go in as UTF-8 variable-length
    strings.
    """
    import h5py

    from slidesim.io.atomic import atomic_path

    path = Path(path)
    for name in datasets:
        field_for(name)  # refuse an unregistered dataset before any file is made
    str_dtype = h5py.string_dtype("utf-8")
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = "slidesim-result"
        f.attrs["format_version"] = FORMAT_VERSION
        for key, value in attrs.items():
            f.attrs[key] = value if value is not None else ""
        for name, data in datasets.items():
            spec = field_for(name)
            arr = np.asarray(data)
            if arr.dtype.kind in "UO":
                arr = np.asarray(arr, dtype=object)
                ds = f.create_dataset(name, data=arr, dtype=str_dtype)
            else:
                if arr.dtype == bool:
                    arr = arr.astype(np.uint8)
                big = arr.size > 4096
                ds = f.create_dataset(name, data=arr, compression="gzip" if big else None,
                                      compression_opts=4 if big else None)
            ds.attrs["units"] = spec.units
            ds.attrs["description"] = spec.description
            ds.attrs["shape"] = spec.shape
            ds.attrs["sha256"] = dataset_digest(arr)
        _attach_dimensions(f, list(datasets))
    return path


def _attach_dimensions(f, names: list[str]) -> None:
    """Make every axis of the datasets ``names`` a named dimension (module docstring); a
    length that disagrees between two datasets of one dimension is a defect (ValueError)."""
    import h5py

    scales: dict[str, Any] = {}

    def scale(group: str, name: str, dim, length: int):
        key = f"{group}/{name}"
        if key in scales:
            if scales[key].shape[0] != length:
                raise ValueError(f"dimension {key}: length {length} here, "
                                 f"{scales[key].shape[0]} elsewhere")
            return scales[key]
        if dim.coordinate == "dataset":
            ds = f[key]
            ds.make_scale(name)
        elif dim.coordinate == "index":
            values = np.arange(length, dtype=np.int32)
            ds = f.create_dataset(key, data=values)
            ds.attrs["units"] = "1"
            ds.attrs["description"] = f"Index of each {name} (coordinate of dimension {name})."
            ds.attrs["sha256"] = dataset_digest(values)
            ds.make_scale(name)
        elif dim.coordinate == "xy":
            values = np.array(["x", "y"], dtype=object)
            ds = f.create_dataset(key, data=values, dtype=h5py.string_dtype("utf-8"))
            ds.attrs["units"] = "1"
            ds.attrs["description"] = "Vector components: x along the slide, y up."
            ds.attrs["sha256"] = dataset_digest(values)
            ds.make_scale(name)
        else:
            ds = f.create_dataset(key, shape=(length,), dtype="f4")
            ds.make_scale(f"{PURE_DIMENSION}{length:>10d}")
        scales[key] = ds
        return ds

    for name in names:
        group = name.split("/")[0]
        ds = f[name]
        for axis, (dim_name, dim) in enumerate(dimensions_of(name)):
            sc = scale(group, dim_name, dim, ds.shape[axis])
            if sc.name != ds.name:  # a coordinate is its own dimension
                ds.dims[axis].attach_scale(sc)


class Result:
    """A result file opened for reading: ``res["series/time"]`` → numpy array, ``res.attrs``,
    ``res.summary`` (dict), ``res.case_text``, ``res.line_names``.

    Reads everything eagerly (result files of the bundled cases are tens of MB at most).
    """

    def __init__(self, path: str | Path):
        import h5py

        self.path = Path(path)
        self.data: dict[str, np.ndarray] = {}
        self.units: dict[str, str] = {}
        with h5py.File(self.path, "r") as f:
            if f.attrs.get("format") != "slidesim-result":
                raise ValueError(f"{self.path} is not a slidesim result file (no format attribute "
                                 "'slidesim-result'); give the result.h5 of `slidesim run`")
            self.attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and not _is_dimension_only(obj):
                    self.data[name] = self._read(name, obj)
                    self.units[name] = obj.attrs.get("units", "")

            f.visititems(visit)

    def to_xarray(self, group: str = "frames"):
        """The datasets of one top-level group (frames, series, disks, section, materials,
        events) as an ``xarray.Dataset`` with the file's named dimensions and units
        (:func:`slidesim.io.result_tables.to_xarray`; needs the ``analysis`` extra)."""
        from slidesim.io.result_tables import to_xarray

        return to_xarray(self, group)

    def to_dataframe(self, table: str = "series"):
        """One table as a ``pandas.DataFrame`` (:func:`slidesim.io.result_tables.to_dataframe`:
        series, frames, contacts, bond_breaks, disks, materials, lines; needs the ``analysis``
        extra)."""
        from slidesim.io.result_tables import to_dataframe

        return to_dataframe(self, table)

    def _read(self, name: str, obj) -> np.ndarray:
        """A dataset's values, checked against the ``sha256`` written with them (files from
        before the checksums have none and are read as they are)."""
        fix = "run the case again, or restore the file from a copy"
        try:
            arr = obj[()]
        except OSError as exc:  # a damaged chunk: HDF5's filters refuse it
            raise CorruptResultError(f"{self.path}: dataset {name} cannot be read ({exc}); the "
                                     f"file is damaged: {fix}") from None
        if obj.dtype.kind == "O":
            arr = np.array([a.decode() if isinstance(a, bytes) else a for a in arr], dtype=object)
        expected = obj.attrs.get("sha256")
        if expected is not None:
            expected = expected.decode() if isinstance(expected, bytes) else str(expected)
            if dataset_digest(arr) != expected:
                raise CorruptResultError(
                    f"{self.path}: dataset {name} is corrupted (its sha256 differs from the one "
                    f"written with it): {fix}")
        return arr

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    def __contains__(self, name: str) -> bool:
        return name in self.data

    @property
    def summary(self) -> dict:
        text = self.attrs.get("summary_json", "")
        return json.loads(text) if text else {}

    @property
    def case_text(self) -> str:
        return str(self.attrs.get("case_text", ""))

    @property
    def line_names(self) -> list[str]:
        return [str(s) for s in self.data.get("section/line_names", [])]

    def line_series(self, line: str) -> dict[str, np.ndarray]:
        """normal_effective, tangential, pore_pressure, force of one line, per step."""
        base = f"series/lines/{line}/"
        return {k[len(base):]: v for k, v in self.data.items() if k.startswith(base)}


def _is_dimension_only(obj) -> bool:
    """Whether ``obj`` is a dimension the writer added rather than a registered dataset (a
    pure netCDF dimension, or the ``disk``/``xy`` coordinate scales)."""
    name = obj.attrs.get("NAME")
    if isinstance(name, bytes):
        name = name.decode("ascii", "replace")
    if obj.attrs.get("CLASS") not in (b"DIMENSION_SCALE", "DIMENSION_SCALE") or name is None:
        return False
    return str(name).startswith(PURE_DIMENSION) or obj.name.split("/")[-1] in ("disk", "xy")


def read_result(path: str | Path) -> Result:
    """Open a ``result.h5`` (see :class:`Result`)."""
    return Result(path)

