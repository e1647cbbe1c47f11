"""The layout of ``result.h5``: every dataset (:func:`fields`), its named dimensions
(:data:`DIMENSIONS`) and the root attributes, rendered as ``docs/outputs.md``
(:func:`registry_markdown`).

Shapes: n = disks at the start of the run (removed disks — erosion — become NaN in later
frames), f = output frames, s = time steps, c = contacts of all frames together, k = points of
a section line, w = points of the water surface, b = bond-breaking events, p = pairs of groups
(materials), domains, lines. Times are seconds since the relaxed state (the start of the
triggers). Each shape symbol is a named dimension of the file (:data:`DIMENSIONS`), written as
an HDF5 dimension scale, so that netCDF readers (xarray with h5netcdf) see ``time``, ``disk``,
``xy`` … rather than ``phony_dim_*``.
"""

from __future__ import annotations

from dataclasses import dataclass

from slidesim.loads.triggers import output_masks

FORMAT_VERSION = 2
"""Bumped when the layout below changes meaning (2: contacts include bonds in tension and
intact bonds without force; tangential forces, bond events, water surface, tables, dimension
scales)."""


@dataclass(frozen=True)
class OutputField:
    """One dataset of the result file: path (``{line}`` per named line), units, shape, text."""

    path: str
    units: str
    shape: str
    description: str


_LISTED: tuple[OutputField, ...] = (
    # ---- static per-disk data
    OutputField("disks/radius", "m", "(n,)", "Disk radius r."),
    OutputField("disks/mass", "kg", "(n,)", "Disk mass ρπr² of the 1 m slice."),
    OutputField("disks/domain", "1", "(n,)", "Domain (layer) index of each disk into "
                "disks/domain_names."),
    OutputField("disks/domain_names", "1", "(domains,)", "Names of the domains (layers), in "
                "section order."),
    OutputField("disks/reference_position", "m", "(n, 2)", "Centre positions at the relaxed "
                "state, from which displacements are measured."),
    OutputField("disks/domain_density", "kg/m³", "(domains,)", "Density of the disks of each "
                "domain (mass over ρ-free area πr²)."),
    # ---- section lines
    OutputField("section/line_names", "1", "(lines,)", "Names of the section lines."),
    OutputField("section/line_roles", "1", "(lines,)", "Role of each line (rupture_surface, "
                "buttress, separation_surface, wall)."),
    OutputField("section/line_length", "m", "(lines,)", "Length of each line's polyline."),
    OutputField("section/line_mu_s", "1", "(lines,)", "Sliding friction μ_s of each line as the "
                "static-phase checks use it (NaN where the scene gives none)."),
    OutputField("section/lines/{line}", "m", "(k, 2)", "Polyline of the named line (x along the "
                "slide direction, y up)."),
    # ---- materials: the contact law of each pair of groups (domains and lines)
    OutputField("materials/group_a", "1", "(p,)", "First group (domain or line) of each pair."),
    OutputField("materials/group_b", "1", "(p,)", "Second group of each pair (a domain–domain "
                "pair of one name is the layer's own law)."),
    OutputField("materials/mu_s", "1", "(p,)", "Sliding friction μ_s (2.41) of the pair, as the "
                "simulation's interaction table holds it (line strengths that weaken during the "
                "run act on the contacts, not on this table)."),
    OutputField("materials/mu_r", "1", "(p,)", "Rolling friction μ_r (2.64) of the pair."),
    OutputField("materials/sigma_a", "N/m", "(p,)", "Bond strength σ_a per metre of bond "
                "length (f_a = σ_a ℓ, 2.69); 0: no bonds."),
    OutputField("materials/delta_cre", "1", "(p,)", "Bond creation gap δ_cre, in units of the "
                "bond length ℓ."),
    OutputField("materials/eps_n", "1", "(p,)", "Normal semi-axis ε_n of the bond's rupture "
                "ellipse, in units of ℓ (fig. 2.17)."),
    OutputField("materials/eps_t", "1", "(p,)", "Tangential semi-axis ε_t of the rupture "
                "ellipse, in units of ℓ."),
    OutputField("materials/restitution_n", "1", "(p,)", "Normal restitution ρ_n (2.39)."),
    OutputField("materials/restitution_t", "1", "(p,)", "Tangential restitution ρ_t."),
    OutputField("materials/restitution_w", "1", "(p,)", "Rotational restitution ρ_w (2.65)."),
    # ---- frames
    OutputField("frames/time", "s", "(f,)", "Time of each output frame since the relaxed state."),
    OutputField("frames/position", "m", "(f, n, 2)", "Disk centre positions; NaN once removed."),
    OutputField("frames/rotation", "rad", "(f, n)", "Disk rotations (counter-clockwise)."),
    OutputField("frames/velocity", "m/s", "(f, n, 2)", "Disk velocities."),
    OutputField("frames/spin", "rad/s", "(f, n)", "Disk spins (counter-clockwise)."),
    OutputField("frames/displacement", "m", "(f, n)", "Distance of each disk from its "
                "reference position."),
    OutputField("frames/water_level", "m", "(f,)", "Water table height at each frame (0 without "
                "a water table)."),
    OutputField("frames/water_table", "m", "(f, w, 2)", "Water table surface at each frame "
                "across the section (the two ends of a plane table, the raised trace of a "
                "polyline table; w = 0 without a water table)."),
    OutputField("frames/contact_offset", "1", "(f + 1,)", "Contacts of frame k are rows "
                "contact_offset[k]:contact_offset[k+1] of the contact_* datasets."),
    OutputField("frames/contact_disk", "1", "(c,)", "Disk index i of each contact carrying a "
                "force or an intact bond."),
    OutputField("frames/contact_other", "1", "(c,)", "Disk index j of a disk–disk contact, −1 "
                "for a disk–line contact."),
    OutputField("frames/contact_end", "m", "(c, 2)", "Far end of the contact segment: centre of "
                "disk j, or the contact point on the line."),
    OutputField("frames/contact_normal_force", "N", "(c,)", "Effective normal force N/Δt "
                "(2.46), positive in compression, negative for a bond in tension."),
    OutputField("frames/contact_tangential_force", "N", "(c,)", "Tangential force T/Δt along "
                "t = (n_y, −n_x), n pointing from the far end to disk i."),
    OutputField("frames/contact_bonded", "1", "(c,)", "1 where the contact carries an intact "
                "bond."),
    # ---- bond-breaking events
    OutputField("events/bond_break_time", "s", "(b,)", "Time of the step in which each bond "
                "broke (bonds of removed disks are not counted)."),
    OutputField("events/bond_break_position", "m", "(b, 2)", "Where it broke: the point between "
                "the two disks (at r_i from disk i), or the disk's contact point on the line."),
    OutputField("events/bond_break_disk", "1", "(b,)", "Disk index i of the broken bond."),
    OutputField("events/bond_break_other", "1", "(b,)", "Disk index j of a disk–disk bond, −1 "
                "for a disk–line bond."),
    OutputField("events/bond_break_line", "1", "(b,)", "Line of a disk–line bond, index into "
                "section/line_names; −1 for a disk–disk bond."),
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
"""Every dataset of ``result.h5`` but the output masks' (:func:`fields` adds them)."""

_MASKS_AFTER = {"frames/displacement": "frames", "series/n_bonds": "series"}
"""Where the output masks' entries go in :func:`fields`: each mask's ``frames/<name>`` after
frames/displacement, its ``series/n_<name>`` after series/n_bonds."""


def mask_fields(part: str) -> list[OutputField]:
    """The entries of the output masks in ``part`` (``"frames"`` or ``"series"``), one per mask
    of :func:`slidesim.loads.triggers.output_masks`, in its order: each mask's trigger (or
    load) declares it, so a new mask needs no edit here."""
    if part == "frames":
        return [OutputField(f"frames/{m.name}", "1", "(f, n)", m.frames) for m in output_masks()]
    return [OutputField(f"series/n_{m.name}", "1", "(s,)", m.series) for m in output_masks()]


def fields() -> tuple[OutputField, ...]:
    """Every dataset of ``result.h5``, in the order of the file's documentation: the listed
    ones and the output masks' (:func:`mask_fields`), read from the trigger registry at each
    call."""
    out: list[OutputField] = []
    for f in _LISTED:
        out.append(f)
        if f.path in _MASKS_AFTER:
            out.extend(mask_fields(_MASKS_AFTER[f.path]))
    return tuple(out)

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
    for f in fields():
        pattern = f.path.split("/")
        if len(pattern) == len(parts) and all(p == q or p == "{line}" for p, q in zip(pattern, parts)):
            return f
    raise KeyError(f"{path!r} is not in the output registry slidesim.io.result_layout.fields()")




@dataclass(frozen=True)
class Dimension:
    """A named dimension: its shape symbol, name in the file, meaning and coordinate.

    coordinate: ``"dataset"`` where a registered dataset is the coordinate (frames/time,
    series/time), ``"index"`` (0 … len−1, written), ``"xy"`` (the labels x, y, written) or
    ``""`` (a dimension without coordinate values)."""

    symbol: str
    name: str
    description: str
    coordinate: str = ""


DIMENSIONS: tuple[Dimension, ...] = (
    Dimension("n", "disk", "disks at the start of the run", "index"),
    Dimension("f", "time", "output frames (in frames/; the coordinate is frames/time, s)",
              "dataset"),
    Dimension("s", "time", "time steps (in series/; the coordinate is series/time, s)",
              "dataset"),
    Dimension("f + 1", "frame_edge", "frame boundaries of the contact lists"),
    Dimension("c", "contact", "contacts of all frames together"),
    Dimension("2", "xy", "vector components, labelled x (along the slide) and y (up)", "xy"),
    Dimension("w", "water_point", "points of the water surface"),
    Dimension("k", "point_{line}", "points of the polyline of one line"),
    Dimension("b", "bond_break", "bond-breaking events"),
    Dimension("p", "pair", "pairs of groups of the materials table"),
    Dimension("domains", "layer", "domains (layers), in section order"),
    Dimension("lines", "line", "lines of the section, in section order"),
)
"""Every dimension of result.h5; each lives in the top-level group of the datasets that use it
(``frames/disk``, ``series/xy``, ``section/point_SR`` …)."""

_SYMBOLS = {d.symbol: d for d in DIMENSIONS}
_COORDINATES = {"frames": "f", "series": "s"}  # top-level group → the symbol of its time


def shape_symbols(shape: str) -> list[str]:
    """``"(f, n, 2)"`` → ``["f", "n", "2"]``."""
    return [p.strip() for p in shape.strip("()").split(",") if p.strip()]


def dimensions_of(path: str) -> list[tuple[str, Dimension]]:
    """The dimensions of a concrete dataset path: (name in the file, Dimension) per axis."""
    spec = field_for(path)
    parts = path.strip("/").split("/")
    line = parts[-1] if "{line}" in spec.path.split("/")[-1] else ""
    if not line and "{line}" in spec.path:
        line = parts[spec.path.split("/").index("{line}")]
    out = []
    for symbol in shape_symbols(spec.shape):
        dim = _SYMBOLS.get(symbol)
        if dim is None:
            raise KeyError(f"{path}: shape symbol {symbol!r} has no entry in DIMENSIONS")
        if symbol in ("f", "s") and _COORDINATES.get(parts[0]) != symbol:
            raise KeyError(f"{path}: time dimension {symbol!r} outside its group")
        out.append((dim.name.replace("{line}", line), dim))
    return out


def registry_markdown(summary_keys=(), criteria_doc: str = "") -> str:
    """docs/outputs.md: the HDF5 layout as Markdown, then the keys of summary.json
    (``summary_keys``: (key, units, meaning) rows) and their definitions (``criteria_doc``),
    which :mod:`slidesim.report.summary_keys` owns and passes
    (:func:`slidesim.report.summary_keys.outputs_markdown`)."""
    lines = [
        "# Outputs of `slidesim run`",
        "",
        "<!-- generated by `python -m slidesim.report.summary_keys > docs/outputs.md` from",
        "     slidesim.io.result_layout and slidesim.report.summary_keys; tests/io/test_hdf5.py",
        "     checks that they agree -->",
        "",
        "`slidesim run CASE --out DIR` writes:",
        "",
        "- `DIR/result.h5`: the result file described below;",
        "- `DIR/summary.json`: the reported quantities (below);",
        "- `DIR/figures/`: each as PNG (200 dpi) and PDF: `boundary_forces` (thesis fig. 5.11: "
        "the static phase in panels of its own, resultants and their changes beside "
        "μ_SR ΔN'_SR (5.10) and −ΔN'_BF (5.11), then the whole run with the four phases "
        "shaded on a 0.5–99.5 % scale, and the water level), `snapshots` (fig. 5.10: the "
        "slope at four frames, disks in their layer's colour, weakened disks marked by a "
        "magenta dot, the water table, a detail at the toe), `deposit_profile` (deposit "
        "thickness along the section) and `energy` (kinetic energy, speeds, water level); "
        "`slidesim plot DIR/result.h5 [--only NAME,…] [--format png,pdf,svg] [--out FOLDER]` "
        "redraws them;",
        "- `DIR/vtk/`: ParaView series (docs/paraview.md): `result.pvd` (the disks, "
        "`frame_NNNNN.vtu`), `contacts.pvd` (line cells with normal and tangential force and "
        "bonded flag), `bond_breaks.pvd` (where bonds broke, up to each frame), "
        "`water_table.pvd`, `section.vtu` (the named lines) and `open_in_paraview.py`; the "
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
        "frames together, k = points of a line, w = points of the water surface, b = bond "
        "breaks, p = pairs of groups. Times are seconds since the relaxed state, "
        "which is when the triggers start. `{line}` stands for each named line of the section "
        "(e.g. SR, BF, SS, HS). Flags are stored as uint8, names as UTF-8 strings.",
        "",
        "| dataset | units | shape | description |",
        "| --- | --- | --- | --- |",
    ]
    for f in fields():
        lines.append(f"| `{f.path}` | {f.units} | {f.shape} | {f.description} |")
    lines += ["", "### Dimensions", "",
              "Every axis is a named dimension (an HDF5 dimension scale in the dataset's "
              "top-level group), so `xarray.open_dataset(path, group=\"frames\", "
              "engine=\"h5netcdf\")` gives `position(time, disk, xy)` with `time` as its "
              "coordinate; `read_result(path).to_xarray(\"frames\")` and "
              "`.to_dataframe(\"series\")` (also frames, contacts, bond_breaks, disks, "
              "materials, lines) do the same from the reader (`pip install "
              "\"slidesim[analysis]\"`).", "",
              "| symbol | dimension | meaning | coordinate |", "| --- | --- | --- | --- |"]
    coordinate = {"dataset": "frames/time or series/time (s)", "index": "0 … n−1",
                  "xy": "`x`, `y`", "": "none"}
    for d in DIMENSIONS:
        lines.append(f"| {d.symbol} | `{d.name}` | {d.description} | "
                     f"{coordinate[d.coordinate]} |")
    lines += ["", "Root attributes:", "", "| attribute | meaning |", "| --- | --- |"]
    for k, v in ROOT_ATTRS.items():
        lines.append(f"| `{k}` | {v} |")
    lines += ["", "## summary.json", "", "| key | units | meaning |", "| --- | --- | --- |"]
    for key, units, text in summary_keys:
        lines.append(f"| `{key}` | {units} | {text} |")
    lines += ["", criteria_doc.strip(), ""]
    return "\n".join(lines)
