"""A result file for the Python data ecosystem: xarray datasets and pandas tables.

:func:`to_xarray` gives one top-level group of ``result.h5`` (frames, series, disks, section,
materials, events) as an ``xarray.Dataset`` whose dimensions are the file's named dimensions
(:data:`slidesim.io.result_layout.DIMENSIONS`: ``time``, ``disk``, ``xy``, ``contact`` …), each
variable with its ``units`` and ``description``; the line series ``series/lines/SR/tangential``
become ``tangential_SR``. :func:`to_dataframe` gives flat tables, one row per time step, disk
and frame, contact, broken bond, disk, pair of groups or line.

xarray and pandas are optional (``pip install "slidesim[analysis]"``); without them these
functions raise :class:`MissingExtraError` naming the extra. They are imported only here.
"""

from __future__ import annotations

import numpy as np

from slidesim.errors import InputError
from slidesim.io.result_layout import dimensions_of, field_for, fields, mask_fields

GROUPS = ("frames", "series", "disks", "section", "materials", "events")
"""Top-level groups :func:`to_xarray` accepts."""

TABLES = ("series", "frames", "contacts", "bond_breaks", "disks", "materials", "lines")
"""Tables :func:`to_dataframe` accepts."""


class MissingExtraError(InputError):
    """An optional dependency is not installed: the message names the extra to install."""


def _require(module: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(
            f"{module} is not installed: install the analysis extra, "
            f'pip install "slidesim[analysis]" (xarray, h5netcdf, pandas)') from None


def _variable_name(path: str, group: str) -> str:
    rest = path[len(group) + 1:]
    if group == "series" and rest.startswith("lines/"):
        _, line, key = rest.split("/")
        return f"{key}_{line}"
    if group == "section" and rest.startswith("lines/"):
        return f"line_{rest.split('/')[1]}"
    return rest


def to_xarray(res, group: str = "frames"):
    """``xarray.Dataset`` of the datasets of ``group`` (module docstring); ``time`` is the
    coordinate of frames and series (s since the relaxed state), ``disk`` the disk index and
    ``xy`` the component labels."""
    xr = _require("xarray")
    if group not in GROUPS:
        raise InputError(f"no group {group!r} in a result file; choose one of {', '.join(GROUPS)}")
    variables, coords = {}, {}
    for path in sorted(res.data):
        if not path.startswith(group + "/"):
            continue
        spec = field_for(path)
        dims = [name for name, _ in dimensions_of(path)]
        values = res.data[path]
        if values.dtype == object:
            values = values.astype(str)
        attrs = {"units": spec.units, "description": spec.description}
        if path in ("frames/time", "series/time"):
            coords["time"] = ("time", values, attrs)
            continue
        variables[_variable_name(path, group)] = (dims, values, attrs)
    if not variables and not coords:
        raise InputError(f"{res.path}: the group {group!r} holds no dataset")
    for name, (dims, values, _) in list(variables.items()):
        for dim, size in zip(dims, np.shape(values)):
            if dim == "disk" and "disk" not in coords:
                coords["disk"] = ("disk", np.arange(size), {"units": "1",
                                                           "description": "disk index"})
            if dim == "xy" and "xy" not in coords:
                coords["xy"] = ("xy", np.array(["x", "y"]), {"units": "1"})
    ds = xr.Dataset(variables, coords=coords)
    ds.attrs = {"source": str(res.path), "group": group,
                "slidesim_version": str(res.attrs.get("slidesim_version", ""))}
    return ds


def to_dataframe(res, table: str = "series"):
    """``pandas.DataFrame`` of one table (units in ``df.attrs["units"]``):

    - ``series``: one row per step (index ``time``), every per-step series and per line
      ``normal_effective_SR``, ``tangential_SR``, ``pore_pressure_SR``, ``force_x_SR`` …;
    - ``frames``: one row per frame and disk present (``time``, ``disk``, ``x``, ``y``,
      ``rotation``, ``vx``, ``vy``, ``spin``, ``displacement``, ``submerged``, ``weakened``,
      ``domain``);
    - ``contacts``: one row per recorded contact (``time``, ``disk``, ``other``, ``end_x``,
      ``end_y``, ``normal_force``, ``tangential_force``, ``bonded``);
    - ``bond_breaks``: one row per broken bond (``time``, ``x``, ``y``, ``disk``, ``other``,
      ``line``);
    - ``disks``: one row per disk (radius, mass, domain, domain_name, x0, y0);
    - ``materials``: one row per pair of groups; ``lines``: one row per line.
    """
    pd = _require("pandas")
    d = res.data
    units: dict[str, str] = {}

    def col(name: str, path: str, values=None):
        units[name] = field_for(path).units
        return values if values is not None else d[path]

    if table == "series":
        t = d["series/time"]
        cols = {k.split("/")[1]: col(k.split("/")[1], k) for k in sorted(d)
                if k.startswith("series/") and k.count("/") == 1 and k != "series/time"}
        for line in res.line_names:
            for key, values in res.line_series(line).items():
                path = f"series/lines/{line}/{key}"
                if values.ndim == 2:
                    cols[f"{key}_x_{line}"] = col(f"{key}_x_{line}", path, values[:, 0])
                    cols[f"{key}_y_{line}"] = col(f"{key}_y_{line}", path, values[:, 1])
                else:
                    cols[f"{key}_{line}"] = col(f"{key}_{line}", path, values)
        df = pd.DataFrame(cols, index=pd.Index(t, name="time"))
        units["time"] = "s"
    elif table == "frames":
        pos = d["frames/position"]
        f, n = pos.shape[:2]
        alive = np.isfinite(pos).all(axis=2)
        k, i = np.nonzero(alive)
        cols = {"time": col("time", "frames/time", d["frames/time"][k]), "disk": i,
                "x": col("x", "frames/position", pos[k, i, 0]),
                "y": col("y", "frames/position", pos[k, i, 1])}
        vel = d["frames/velocity"]
        cols["vx"] = col("vx", "frames/velocity", vel[k, i, 0])
        cols["vy"] = col("vy", "frames/velocity", vel[k, i, 1])
        masks = [f.path[len("frames/"):] for f in mask_fields("frames") if f.path in d]
        for key in ("rotation", "spin", "displacement", *masks):
            cols[key] = col(key, f"frames/{key}", d[f"frames/{key}"][k, i])
        cols["domain"] = col("domain", "disks/domain", d["disks/domain"][i])
        df = pd.DataFrame(cols)
    elif table == "contacts":
        off = d["frames/contact_offset"]
        frame = np.repeat(np.arange(len(off) - 1), np.diff(off))
        cols = {"time": col("time", "frames/time", d["frames/time"][frame]),
                "disk": col("disk", "frames/contact_disk"),
                "other": col("other", "frames/contact_other"),
                "end_x": col("end_x", "frames/contact_end", d["frames/contact_end"][:, 0]),
                "end_y": col("end_y", "frames/contact_end", d["frames/contact_end"][:, 1]),
                "normal_force": col("normal_force", "frames/contact_normal_force")}
        if "frames/contact_tangential_force" in d:
            cols["tangential_force"] = col("tangential_force", "frames/contact_tangential_force")
        cols["bonded"] = col("bonded", "frames/contact_bonded")
        df = pd.DataFrame(cols)
    elif table == "bond_breaks":
        if "events/bond_break_time" not in d:
            raise InputError(f"{res.path} has no bond events (written before slidesim recorded "
                             "them): run the case again")
        pos = d["events/bond_break_position"]
        df = pd.DataFrame({"time": col("time", "events/bond_break_time"),
                           "x": col("x", "events/bond_break_position", pos[:, 0]),
                           "y": col("y", "events/bond_break_position", pos[:, 1]),
                           "disk": col("disk", "events/bond_break_disk"),
                           "other": col("other", "events/bond_break_other"),
                           "line": col("line", "events/bond_break_line")})
    elif table == "disks":
        names = np.array([str(s) for s in d["disks/domain_names"]] + ["?"])
        domain = d["disks/domain"]
        ref = d["disks/reference_position"]
        df = pd.DataFrame({"radius": col("radius", "disks/radius"),
                           "mass": col("mass", "disks/mass"),
                           "domain": col("domain", "disks/domain"),
                           "domain_name": names[np.clip(domain, -1, len(names) - 2)],
                           "x0": col("x0", "disks/reference_position", ref[:, 0]),
                           "y0": col("y0", "disks/reference_position", ref[:, 1])},
                          index=pd.Index(np.arange(len(domain)), name="disk"))
    elif table in ("materials", "lines"):
        prefix = "materials/" if table == "materials" else "section/line_"
        cols = {}
        order = [f.path for f in fields() if f.path in d]  # the registry's order
        for k in order:
            if k.startswith(prefix) and "/lines/" not in k:
                name = k[len(prefix):] if table == "materials" else k[len("section/"):]
                values = d[k]
                cols[name] = col(name, k, values.astype(str) if values.dtype == object else values)
        if not cols:
            raise InputError(f"{res.path} has no {table} table (written before slidesim stored "
                             "it): run the case again")
        df = pd.DataFrame(cols)
    else:
        raise InputError(f"no table {table!r}; choose one of {', '.join(TABLES)}")
    df.attrs["units"] = units
    df.attrs["source"] = str(res.path)
    return df
