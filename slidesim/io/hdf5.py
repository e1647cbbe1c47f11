"""The result file of ``slidesim run`` (``result.h5``): writer, reader and the output registry.

Every dataset the writer may create is declared once in :data:`FIELDS` with its units, shape and
description (STYLE habit 8); the writer copies them into the ``units`` and ``description``
attributes, and ``docs/outputs.md`` is generated from the same registry
(:func:`registry_markdown`). Paths with ``{line}`` are repeated for every named line of the
section. The root carries the case file text, the software version and the format version.

Shapes: n = disks at the start of the run (removed disks — erosion — become NaN in later
frames), f = output frames, s = time steps, c = contacts of all frames together, k = points of
a section line. Times are seconds since the relaxed state (the start of the triggers).

The file is written atomically (:mod:`slidesim.io.atomic`), so a reader never sees a
half-written result. Every dataset carries a ``sha256`` attribute, the digest of its values as
written (:func:`dataset_digest`); the reader recomputes it and refuses a file whose data
changed (:class:`CorruptResultError`, naming the dataset).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slidesim.errors import InputError

FORMAT_VERSION = 1
"""Bumped when the layout below changes meaning."""


@dataclass(frozen=True)
class OutputField:
    """One dataset of the result file: path (``{line}`` per named line), units, shape, text."""

    path: str
    units: str
    shape: str
    description: str


FIELDS: tuple[OutputField, ...] = (
    # ---- static per-disk data
    OutputField("disks/radius", "m", "(n,)", "Disk radius r."),
    OutputField("disks/mass", "kg", "(n,)", "Disk mass ρπr² of the 1 m slice."),
    OutputField("disks/domain", "1", "(n,)", "Domain (layer) index of each disk into "
                "disks/domain_names."),
    OutputField("disks/domain_names", "1", "(domains,)", "Names of the domains (layers), in "
                "section order."),
    OutputField("disks/reference_position", "m", "(n, 2)", "Centre positions at the relaxed "
                "state, from which displacements are measured."),
    # ---- section lines
    OutputField("section/line_names", "1", "(lines,)", "Names of the section lines."),
    OutputField("section/line_roles", "1", "(lines,)", "Role of each line (rupture_surface, "
                "buttress, separation_surface, wall)."),
    OutputField("section/lines/{line}", "m", "(k, 2)", "Polyline of the named line (x along the "
                "slide direction, y up)."),
    # ---- frames
    OutputField("frames/time", "s", "(f,)", "Time of each output frame since the relaxed state."),
    OutputField("frames/position", "m", "(f, n, 2)", "Disk centre positions; NaN once removed."),
    OutputField("frames/rotation", "rad", "(f, n)", "Disk rotations (counter-clockwise)."),
    OutputField("frames/velocity", "m/s", "(f, n, 2)", "Disk velocities."),
    OutputField("frames/spin", "rad/s", "(f, n)", "Disk spins (counter-clockwise)."),
    OutputField("frames/displacement", "m", "(f, n)", "Distance of each disk from its "
                "reference position."),
    OutputField("frames/submerged", "1", "(f, n)", "1 where the disk is below the water table "
                "and still carries buoyancy (displacement below the water table's D_c)."),
    OutputField("frames/weakened", "1", "(f, n)", "1 where a line's strength for this disk has "
                "dropped (bond broken or slip past D_c)."),
    OutputField("frames/water_level", "m", "(f,)", "Water table height at each frame (0 without "
                "a water table)."),
    OutputField("frames/contact_offset", "1", "(f + 1,)", "Contacts of frame k are rows "
                "contact_offset[k]:contact_offset[k+1] of the contact_* datasets."),
    OutputField("frames/contact_disk", "1", "(c,)", "Disk index i of each contact."),
    OutputField("frames/contact_other", "1", "(c,)", "Disk index j of a disk–disk contact, −1 "
                "for a disk–line contact."),
    OutputField("frames/contact_end", "m", "(c, 2)", "Far end of the contact segment: centre of "
                "disk j, or the contact point on the line."),
    OutputField("frames/contact_normal_force", "N", "(c,)", "Effective normal force N/Δt "
                "(2.46), positive in compression."),
    OutputField("frames/contact_bonded", "1", "(c,)", "1 where the contact carries an intact "
                "bond."),
    # ---- time series per step
    OutputField("series/time", "s", "(s,)", "Time at the end of each step since the relaxed "
                "state."),
    OutputField("series/water_level", "m", "(s,)", "Water table height (0 without a water "
                "table)."),
    OutputField("series/kinetic_energy", "J", "(s,)", "Total kinetic energy, translation and "
                "rotation (per metre of slice)."),
    OutputField("series/max_velocity", "m/s", "(s,)", "Largest disk speed."),
    OutputField("series/mean_velocity", "m/s", "(s,)", "Mean disk speed."),
    OutputField("series/sweeps", "1", "(s,)", "Gauss–Seidel sweeps of the step."),
    OutputField("series/residual", "1", "(s,)", "Final convergence measure of the step."),
    OutputField("series/converged", "1", "(s,)", "1 where the solver reached its tolerance."),
    OutputField("series/max_overlap", "m", "(s,)", "Largest overlap at the end of the step."),
    OutputField("series/n_contacts", "1", "(s,)", "Contacts in the contact list."),
    OutputField("series/n_bonds", "1", "(s,)", "Intact bonds."),
    OutputField("series/n_submerged", "1", "(s,)", "Disks carrying buoyancy."),
    OutputField("series/n_weakened", "1", "(s,)", "Disks for which a line has weakened."),
    OutputField("series/work_gravity", "J", "(s,)", "Work of gravity on the disks over the step, "
                "m g · Δx (energy ledger, slidesim.step.energy)."),
    OutputField("series/work_loads", "J", "(s,)", "Work of every load (gravity, buoyancy, "
                "seismic) on the disks over the step."),
    OutputField("series/work_contacts", "J", "(s,)", "Work of the contact impulses on the disks "
                "over the step: < 0 dissipated, > 0 created by the solver; ΔKE = work_loads + "
                "work_contacts."),
    OutputField("series/lines/{line}/normal_effective", "N", "(s,)", "Effective normal "
                "resultant N' of the contact forces on the line (compression > 0)."),
    OutputField("series/lines/{line}/tangential", "N", "(s,)", "Tangential resultant T along the "
                "line's direction (first point → last)."),
    OutputField("series/lines/{line}/pore_pressure", "N", "(s,)", "Pore-pressure resultant U on "
                "the line (0 without a water table)."),
    OutputField("series/lines/{line}/force", "N", "(s, 2)", "Vector sum of the contact forces of "
                "the disks on the line."),
)
"""Every dataset of ``result.h5``."""

ROOT_ATTRS: dict[str, str] = {
    "format": "'slidesim-result'",
    "format_version": "layout version (FORMAT_VERSION)",
    "slidesim_version": "version of slidesim that wrote the file",
    "case_text": "the case file's text as read",
    "case_path": "absolute path of the case file ('' if built in code)",
    "description": "one line: what the file is",
    "dt_s": "time step Δt (s)",
    "status": "how the run ended: equilibrium, duration, until (interrupted on purpose)",
    "summary_json": "summary.json as a JSON string",
}
"""Attributes of the root group."""


def field_for(path: str) -> OutputField:
    """The registry entry of a concrete dataset path (``series/lines/SR/tangential`` → the
    ``{line}`` entry)."""
    parts = path.strip("/").split("/")
    for f in FIELDS:
        pattern = f.path.split("/")
        if len(pattern) == len(parts) and all(p == q or p == "{line}" for p, q in zip(pattern, parts)):
            return f
    raise KeyError(f"{path!r} is not in the output registry slidesim.io.hdf5.FIELDS")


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

    Every dataset must be in :data:`FIELDS` (its units and description are attached, and the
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
    return path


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
                if isinstance(obj, h5py.Dataset):
                    self.data[name] = self._read(name, obj)
                    self.units[name] = obj.attrs.get("units", "")

            f.visititems(visit)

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


def read_result(path: str | Path) -> Result:
    """Open a ``result.h5`` (see :class:`Result`)."""
    return Result(path)


def registry_markdown() -> str:
    """The HDF5 layout as Markdown (the body of docs/outputs.md)."""
    lines = [
        "# Outputs of `slidesim run`",
        "",
        "<!-- generated by `python -m slidesim.io.hdf5 > docs/outputs.md` from",
        "     slidesim.io.hdf5.FIELDS; tests/io/test_hdf5.py checks that they agree -->",
        "",
        "`slidesim run CASE --out DIR` writes:",
        "",
        "- `DIR/result.h5`: the result file described below;",
        "- `DIR/summary.json`: the reported quantities (below);",
        "- `DIR/figures/`: `boundary_forces.png` (line resultants against time with the four "
        "phases, thesis fig. 5.11), `snapshots.png` (the slope coloured by layer, submerged and "
        "weakened disks, fig. 5.10), `deposit_profile.png` (deposit thickness along the section), "
        "`energy.png` (kinetic energy, speeds and water level);",
        "- `DIR/vtk/`: `result.pvd` and one `frame_NNNNN.vtu` per output frame (disks as points, "
        "contacts as lines), plus `section.vtu` (the lines of the section), for ParaView; the "
        "same files come from `slidesim export-vtk DIR/result.h5 VTKDIR`;",
        "- `DIR/checkpoint.npz`: the latest checkpoint (`--resume` continues from it), written "
        "every 10 s of simulated time, on Ctrl-C at the end of the current step, and once more "
        "at the end of the run, where it stays (the final state; delete it once the run is "
        "done: 28 MB for quick.yaml, 234 MB for full.yaml). It is data only "
        "(`slidesim.io.checkpoint`: a NumPy archive of arrays and JSON, read with "
        "`allow_pickle=False`, never a pickle), with a schema version and a sha256 of its "
        "content: an empty, truncated, altered or foreign file is refused (exit 2) rather "
        "than resumed from, and so is the pickled `checkpoint.pkl` of earlier versions. It "
        "carries the identity of the prepared scene (its cache key) and of the case's content "
        "(`slidesim.run.case_identity`: the validated case, not its file's text), and "
        "`--resume` refuses a checkpoint whose identity differs: a changed value refuses, an "
        "edited comment does not;",
        "- `DIR/.slidesim.lock`: the folder's lock while a run writes into it (a second run "
        "into the same `--out` stops at once, exit 2).",
        "",
        "Every file is written atomically (a temporary file of a random name in the same "
        "folder, then renamed: a reader never sees half a file, and no link planted in the "
        "folder is followed). A folder that holds a run (result.h5, summary.json or a "
        "checkpoint) is refused unless `--resume` continues it or `--overwrite` replaces it; "
        "`--overwrite` removes only the files listed above (and the run's figures and VTK "
        "series), nothing else in the folder. The folder is checked writable before the "
        "preparation starts.",
        "",
        "## result.h5",
        "",
        "Every dataset carries the attributes `units` (`1`: dimensionless or a count/flag), "
        "`description`, `shape` and `sha256`, the digest of its values as written "
        "(`slidesim.io.hdf5.dataset_digest`); `read_result` and `slidesim export-vtk` "
        "recompute it and refuse a file whose data changed (exit 2, the dataset named). Shapes: n = disks at the start of the run (removed disks "
        "become NaN in later frames), f = output frames, s = time steps, c = contacts of all "
        "frames together, k = points of a line. Times are seconds since the relaxed state, "
        "which is when the triggers start. `{line}` stands for each named line of the section "
        "(e.g. SR, BF, SS, HS). Flags are stored as uint8, names as UTF-8 strings.",
        "",
        "| dataset | units | shape | description |",
        "| --- | --- | --- | --- |",
    ]
    for f in FIELDS:
        lines.append(f"| `{f.path}` | {f.units} | {f.shape} | {f.description} |")
    lines += ["", "Root attributes:", "", "| attribute | meaning |", "| --- | --- |"]
    for k, v in ROOT_ATTRS.items():
        lines.append(f"| `{k}` | {v} |")
    from slidesim.run import SUMMARY_KEYS

    lines += ["", "## summary.json", "", "| key | units | meaning |", "| --- | --- | --- |"]
    for key, units, text in SUMMARY_KEYS:
        lines.append(f"| `{key}` | {units} | {text} |")
    from slidesim.run import CRITERIA_DOC

    lines += ["", CRITERIA_DOC.strip(), ""]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(registry_markdown(), end="")
