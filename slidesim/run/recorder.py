"""The recorder of a landslide run: per-step series, output frames and bond-breaking events,
kept as Python lists while the run goes (cheap appends), turned into the result datasets at the
end (:meth:`Recorder.datasets`, the layout of :mod:`slidesim.io.result_layout`) and
checkpointed as one array per list (:mod:`slidesim.io.checkpoint`).

Bond events: after every step the bond list is compared with the previous one (by the bonds'
original disk ids, so removed disks do not renumber them); a bond that vanished while both its
bodies are still there broke during the step, and its time, bodies and location (the point
between the two disks, or the disk's contact point on the line) are appended to ``events``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from slidesim.loads.triggers import output_mask_names

if TYPE_CHECKING:
    from slidesim.run import RunScene


EVENT_KEYS = ("time", "position", "disk", "other", "line")
"""Fields of a bond-breaking event (``events/bond_break_*`` in result.h5)."""

_LINE_CODE = np.int64(1) << 31
"""Added to a segment index in a bond's code (:func:`bond_codes`): disk ids stay below it."""


def bond_codes(sim, disk_id: np.ndarray) -> np.ndarray:
    """(b,) int64 identity of each intact bond that survives disk removals: the original id of
    disk i times 2³², plus the original id of disk j (disk–disk, smaller id first) or
    2³¹ + the segment index (disk–line)."""
    from slidesim.state import DISK_DISK

    b = sim.bonds
    if not b.n:
        return np.zeros(0, np.int64)
    oi = disk_id[b.i].astype(np.int64)
    dd = b.kind == DISK_DISK
    oj = np.where(dd, disk_id[np.where(dd, b.j, 0)], _LINE_CODE + b.j).astype(np.int64)
    first = np.where(dd, np.minimum(oi, oj), oi)
    second = np.where(dd, np.maximum(oi, oj), oj)
    return (first << 32) | second


def water_surface(water, t: float, x_range: tuple[float, float]) -> np.ndarray:
    """(w, 2) m, the water table's surface at time ``t`` across ``x_range`` (m): the two
    ends of a plane table, the raised trace of a polyline table; (0, 2) without water."""
    if water is None:
        return np.zeros((0, 2))
    h = float(max(0.0, water.level(t)))
    geometry = water.geometry
    if hasattr(geometry, "anchor"):  # PlaneTable: (p − anchor)·n = h
        n = geometry.normal
        tangent = np.array([n[1], -n[0]])
        base = np.asarray(geometry.anchor, float) + h * n
        xs = np.asarray(x_range, float)
        return base + np.outer((xs - base[0]) / tangent[0], tangent)
    return np.asarray(geometry.points, float) + [0.0, h]  # PolylineTable: raised vertically


class Recorder:
    """Per-step series and output frames, as Python lists (cheap appends; checkpointed by
    :mod:`slidesim.io.checkpoint` as one array per list)."""

    STEP_KEYS = ("time", "water_level", "kinetic_energy", "max_velocity", "mean_velocity",
                 "sweeps", "residual", "converged", "max_overlap", "n_contacts", "n_bonds",
                 "n_{mask}", "work_gravity", "work_loads", "work_contacts")
    """The per-step series; ``n_{mask}``: one count per registered output mask
    (:func:`~slidesim.loads.triggers.output_masks`, e.g. n_submerged, n_weakened)."""
    COUNT_KEYS = ("sweeps", "n_contacts", "n_bonds", "n_{mask}")
    """The integer series (int32 in result.h5)."""
    FRAME_ARRAYS = ("time", "position", "rotation", "velocity", "spin", "displacement",
                    "{mask}", "water_level")
    """The frames kept as one array of all frames (the contacts are concatenated); ``{mask}``:
    one per registered output mask (submerged, weakened, ...)."""

    def __init__(self, n_disks: int, line_names: list[str]):
        self.n0 = n_disks
        self.line_names = list(line_names)
        self.masks = output_mask_names()
        self.step_keys = _with_masks(self.STEP_KEYS, self.masks)
        self.count_keys = _with_masks(self.COUNT_KEYS, self.masks)
        self.frame_arrays = _with_masks(self.FRAME_ARRAYS, self.masks)
        self.steps: dict[str, list] = {k: [] for k in self.step_keys}
        self.lines: dict[str, dict[str, list]] = {
            name: {"normal_effective": [], "tangential": [], "pore_pressure": [], "force": []}
            for name in line_names}
        self.frames: dict[str, list] = {k: [] for k in (
            *self.frame_arrays, "water_table", "contact_disk", "contact_other", "contact_end",
            "contact_normal_force", "contact_tangential_force", "contact_bonded")}
        self.events: dict[str, list] = {k: [] for k in EVENT_KEYS}
        self.disk_id = np.arange(n_disks)
        self.static: dict[str, np.ndarray] = {}
        self.bonds: dict[str, np.ndarray] | None = None  # the bond list after the last step

    def capture_static(self, sim) -> None:
        """Static per-disk data at the start of the run (kept for disks removed later)."""
        self.static = {"disks/radius": sim.disks.r.copy(), "disks/mass": sim.disks.mass.copy(),
                       "disks/domain": sim.disks.group.astype(np.int32).copy(),
                       "disks/reference_position": sim.disks.x_ref.copy()}
        self._remember_bonds(sim)

    def remap(self, new_index: np.ndarray) -> None:
        """Follow a removal of disks (``new_index[old]``: new index or −1): ``disk_id`` keeps
        the original index of each current disk. The run registers it with
        :meth:`Simulation.on_remove_disks`."""
        self.disk_id = self.disk_id[np.asarray(new_index) >= 0]

    def _remember_bonds(self, sim) -> None:
        self.bonds = {"key": sim.bonds.key.copy(), "code": bond_codes(sim, self.disk_id)}

    def record_bond_breaks(self, sim, t_rel: float) -> None:
        """Append the bonds that broke during the last step to ``events`` (module docstring)."""
        if self.bonds is None:  # a checkpoint from before the events: start from now
            self._remember_bonds(sim)
            return
        if np.array_equal(sim.bonds.key, self.bonds["key"]):
            return
        before = self.bonds["code"]
        gone = before[~np.isin(before, bond_codes(sim, self.disk_id))]
        self._remember_bonds(sim)
        if not len(gone):
            return
        index_of = np.full(self.n0, -1, np.int64)
        index_of[self.disk_id] = np.arange(len(self.disk_id))
        first, second = gone >> 32, gone & 0xFFFFFFFF
        on_line = second >= _LINE_CODE
        i = index_of[first]
        j = np.where(on_line, -1, index_of[np.where(on_line, 0, second)])
        alive = (i >= 0) & (on_line | (j >= 0))  # a removed disk's bonds did not break
        x, r = sim.disks.x, sim.disks.r
        body_of = {sim.line_index(name): k for k, name in enumerate(self.line_names)}
        for k in np.flatnonzero(alive):
            if on_line[k]:
                seg = int(second[k] - _LINE_CODE)
                a, b = sim.segments.a[seg], sim.segments.b[seg]
                u = np.clip(np.dot(x[i[k]] - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
                where, other = a + u * (b - a), -1
                line = body_of.get(int(sim.segments.body[seg]), -1)
            else:
                ri, rj = r[i[k]], r[j[k]]
                where = x[i[k]] + (x[j[k]] - x[i[k]]) * ri / (ri + rj)
                other, line = int(second[k]), -1
            ev = self.events
            ev["time"].append(t_rel)
            ev["position"].append(np.asarray(where, float))
            ev["disk"].append(int(first[k]))
            ev["other"].append(other)
            ev["line"].append(line)

    def state(self) -> dict:
        return {"n0": self.n0, "line_names": self.line_names, "steps": self.steps,
                "lines": self.lines, "frames": self.frames, "disk_id": self.disk_id,
                "static": self.static, "events": self.events,
                "bonds": self.bonds if self.bonds is not None else {}}

    @classmethod
    def from_state(cls, state: dict) -> "Recorder":
        rec = cls(state["n0"], state["line_names"])
        rec.steps, rec.lines, rec.frames = state["steps"], state["lines"], state["frames"]
        rec.disk_id, rec.static = state["disk_id"], state["static"]
        rec.events = state.get("events") or rec.events  # checkpoints before the events: none
        rec.bonds = state.get("bonds") or None
        return rec

    def _full(self, values, fill=np.nan):
        """Per-disk values of the current disks → (n0, ...), ``fill`` for removed disks."""
        values = np.asarray(values)
        dtype = float if isinstance(fill, float) and fill != fill else values.dtype
        out = np.full((self.n0,) + values.shape[1:], fill, dtype=dtype)
        out[self.disk_id] = values
        return out

    def record_step(self, scene: RunScene, stats, t_rel: float,
                    masks: dict[str, np.ndarray]) -> None:
        """Append the step's row of the series; ``masks``: :meth:`RunScene.output_masks`."""
        sim = scene.sim
        speed = np.sqrt(np.einsum("ij,ij->i", sim.disks.v, sim.disks.v))
        row = self.steps
        row["time"].append(t_rel)
        row["water_level"].append(scene.water_level())
        row["kinetic_energy"].append(stats.kinetic_energy)
        row["max_velocity"].append(stats.max_velocity)
        row["mean_velocity"].append(float(speed.mean()) if len(speed) else 0.0)
        row["sweeps"].append(stats.sweeps)
        row["residual"].append(stats.residual)
        row["converged"].append(stats.converged)
        row["max_overlap"].append(stats.max_overlap)
        row["n_contacts"].append(stats.n_contacts)
        row["n_bonds"].append(stats.n_bonds)
        for name in self.masks:
            row[f"n_{name}"].append(int(np.count_nonzero(masks[name])))
        row["work_gravity"].append(float(sim.load_work.get("Gravity", 0.0)))
        row["work_loads"].append(stats.load_work)
        row["work_contacts"].append(stats.contact_work)
        self.record_bond_breaks(sim, t_rel)
        for name, res in sim.line_resultants(self.line_names).items():
            pore = scene.pore_pressure(sim, name) if scene.pore_pressure is not None else 0.0
            d = self.lines[name]
            d["normal_effective"].append(float(res.normal))
            d["tangential"].append(float(res.tangential))
            d["pore_pressure"].append(float(pore))
            d["force"].append(np.asarray(res.force, float).copy())

    def record_frame(self, scene: RunScene, t_rel: float, masks: dict[str, np.ndarray]) -> None:
        """Append an output frame; ``masks``: :meth:`RunScene.output_masks`."""
        from slidesim.state import DISK_DISK

        sim = scene.sim
        disks = sim.disks
        fr = self.frames
        fr["time"].append(t_rel)
        fr["position"].append(self._full(disks.x))
        fr["rotation"].append(self._full(disks.theta))
        fr["velocity"].append(self._full(disks.v))
        fr["spin"].append(self._full(disks.omega))
        fr["displacement"].append(self._full(sim.displacement()))
        for name in self.masks:
            fr[name].append(self._full(np.asarray(masks[name], np.uint8), fill=0))
        fr["water_level"].append(scene.water_level())
        fr["water_table"].append(water_surface(scene.water, sim.t, _x_range(scene)))
        c = sim.contacts
        force = c.impulse[:, 0] / sim.dt if c.n else np.zeros(0)
        tangential = c.impulse[:, 1] / sim.dt if c.n else np.zeros(0)
        keep = (force != 0) | (c.bond >= 0)  # carrying a force (compression or a bond's
        #                                      tension) or holding an intact bond
        i, j, kind = c.i[keep], c.j[keep], c.kind[keep]
        dd = kind == DISK_DISK
        other = np.where(dd, self.disk_id[np.where(dd, j, 0)], -1)
        # far end: centre of j, or the contact point on the line (centre − (r + gap) n)
        end = np.where(dd[:, None], disks.x[np.where(dd, j, 0)],
                       disks.x[i] - (disks.r[i] + c.gap[keep])[:, None] * c.normal[keep])
        fr["contact_disk"].append(self.disk_id[i].astype(np.int32))
        fr["contact_other"].append(other.astype(np.int32))
        fr["contact_end"].append(end)
        fr["contact_normal_force"].append(force[keep])
        fr["contact_tangential_force"].append(tangential[keep])
        fr["contact_bonded"].append((c.bond[keep] >= 0).astype(np.uint8))

    def datasets(self, scene: RunScene) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k, v in self.steps.items():
            dtype = bool if k == "converged" else (np.int32 if k in self.count_keys else float)
            out[f"series/{k}"] = np.asarray(v, dtype)
        for name, d in self.lines.items():
            for k, v in d.items():
                out[f"series/lines/{name}/{k}"] = (np.asarray(v, float).reshape(-1, 2)
                                                   if k == "force" else np.asarray(v, float))
        fr = self.frames
        for k in self.frame_arrays:
            out[f"frames/{k}"] = np.asarray(fr[k])
        out["frames/water_table"] = np.asarray(fr["water_table"], float).reshape(
            len(fr["time"]), -1, 2)
        counts = [len(a) for a in fr["contact_disk"]]
        out["frames/contact_offset"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for k in ("contact_disk", "contact_other", "contact_normal_force",
                  "contact_tangential_force", "contact_bonded"):
            out[f"frames/{k}"] = np.concatenate(fr[k]) if fr[k] else np.zeros(0)
        out["frames/contact_end"] = (np.concatenate(fr["contact_end"]) if fr["contact_end"]
                                     else np.zeros((0, 2)))
        ev = self.events
        out["events/bond_break_time"] = np.asarray(ev["time"], float)
        out["events/bond_break_position"] = np.asarray(ev["position"], float).reshape(-1, 2)
        for k in ("disk", "other", "line"):
            out[f"events/bond_break_{k}"] = np.asarray(ev[k], np.int32)
        out.update(tables(scene))
        return out


def _with_masks(keys: tuple[str, ...], masks: tuple[str, ...]) -> tuple[str, ...]:
    """``keys`` with each one holding ``{mask}`` repeated once per mask name, in place."""
    return tuple(k.format(mask=m) for k in keys for m in (masks if "{mask}" in k else ("",)))


def _x_range(scene: RunScene) -> tuple[float, float]:
    """x extent of the section's lines, m (where the water surface is drawn)."""
    xs = np.concatenate([np.asarray(p, float)[:, 0] for _, p in scene.lines.values()])
    return float(xs.min()), float(xs.max())


def tables(scene: RunScene) -> dict[str, np.ndarray]:
    """The materials and lines tables of result.h5: the contact law of every pair of groups
    at the start of the run (domain–domain and domain–line, as the simulation holds them), the
    density of each domain and the friction and length of each line."""
    from slidesim.interactions import PARAMETERS

    sim = scene.sim
    table = sim.table
    arrays = table.arrays()
    pairs = [(a, b) for a in range(len(table.names)) for b in range(a, len(table.names))
             if "domain" in (table.kinds[a], table.kinds[b])]
    out: dict[str, np.ndarray] = {
        "materials/group_a": np.array([table.names[a] for a, _ in pairs], dtype=object),
        "materials/group_b": np.array([table.names[b] for _, b in pairs], dtype=object)}
    for name in PARAMETERS:
        out[f"materials/{name}"] = np.array([arrays[name][a, b] for a, b in pairs], float)
    group = sim.disks.group
    density = np.full(len(scene.domain_names), np.nan)
    for k, name in enumerate(scene.domain_names):
        if name in table.names:
            mask = group == table.index(name)
            if mask.any():
                area = np.pi * sim.disks.r[mask] ** 2
                density[k] = float(sim.disks.mass[mask].sum() / area.sum())
    out["disks/domain_density"] = density
    out["section/line_length"] = np.array([
        float(np.linalg.norm(np.diff(np.asarray(p, float), axis=0), axis=1).sum())
        for _, p in scene.lines.values()])
    out["section/line_mu_s"] = np.array([scene.line_friction.get(n, np.nan)
                                         for n in scene.lines], float)
    return out
