"""The recorder of a landslide run: per-step series and output frames, kept as Python lists
while the run goes (cheap appends), turned into the result datasets at the end
(:meth:`Recorder.datasets`, the layout of :mod:`slidesim.io.hdf5`) and checkpointed as one
array per list (:mod:`slidesim.io.checkpoint`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from slidesim.run import RunScene


class Recorder:
    """Per-step series and output frames, as Python lists (cheap appends; checkpointed by
    :mod:`slidesim.io.checkpoint` as one array per list)."""

    STEP_KEYS = ("time", "water_level", "kinetic_energy", "max_velocity", "mean_velocity",
                 "sweeps", "residual", "converged", "max_overlap", "n_contacts", "n_bonds",
                 "n_submerged", "n_weakened", "work_gravity", "work_loads", "work_contacts")

    def __init__(self, n_disks: int, line_names: list[str]):
        self.n0 = n_disks
        self.line_names = list(line_names)
        self.steps: dict[str, list] = {k: [] for k in self.STEP_KEYS}
        self.lines: dict[str, dict[str, list]] = {
            name: {"normal_effective": [], "tangential": [], "pore_pressure": [], "force": []}
            for name in line_names}
        self.frames: dict[str, list] = {k: [] for k in (
            "time", "position", "rotation", "velocity", "spin", "displacement", "submerged",
            "weakened", "water_level", "contact_disk", "contact_other", "contact_end",
            "contact_normal_force", "contact_bonded")}
        self.disk_id = np.arange(n_disks)
        self.static: dict[str, np.ndarray] = {}

    def capture_static(self, sim) -> None:
        """Static per-disk data at the start of the run (kept for disks removed later)."""
        self.static = {"disks/radius": sim.disks.r.copy(), "disks/mass": sim.disks.mass.copy(),
                       "disks/domain": sim.disks.group.astype(np.int32).copy(),
                       "disks/reference_position": sim.disks.x_ref.copy()}

    def state(self) -> dict:
        return {"n0": self.n0, "line_names": self.line_names, "steps": self.steps,
                "lines": self.lines, "frames": self.frames, "disk_id": self.disk_id,
                "static": self.static}

    @classmethod
    def from_state(cls, state: dict) -> "Recorder":
        rec = cls(state["n0"], state["line_names"])
        rec.steps, rec.lines, rec.frames = state["steps"], state["lines"], state["frames"]
        rec.disk_id, rec.static = state["disk_id"], state["static"]
        return rec

    def _full(self, values, fill=np.nan):
        """Per-disk values of the current disks → (n0, ...), ``fill`` for removed disks."""
        values = np.asarray(values)
        dtype = float if isinstance(fill, float) and fill != fill else values.dtype
        out = np.full((self.n0,) + values.shape[1:], fill, dtype=dtype)
        out[self.disk_id] = values
        return out

    def record_step(self, scene: RunScene, stats, t_rel: float, submerged, weakened) -> None:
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
        row["n_submerged"].append(int(np.count_nonzero(submerged)))
        row["n_weakened"].append(int(np.count_nonzero(weakened)))
        row["work_gravity"].append(float(sim.load_work.get("Gravity", 0.0)))
        row["work_loads"].append(stats.load_work)
        row["work_contacts"].append(stats.contact_work)
        for name in self.line_names:
            res = sim.line_resultant(name)
            pore = scene.pore_pressure(sim, name) if scene.pore_pressure is not None else 0.0
            d = self.lines[name]
            d["normal_effective"].append(float(res.normal))
            d["tangential"].append(float(res.tangential))
            d["pore_pressure"].append(float(pore))
            d["force"].append(np.asarray(res.force, float).copy())

    def record_frame(self, scene: RunScene, t_rel: float, submerged, weakened) -> None:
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
        fr["submerged"].append(self._full(np.asarray(submerged, np.uint8), fill=0))
        fr["weakened"].append(self._full(np.asarray(weakened, np.uint8), fill=0))
        fr["water_level"].append(scene.water_level())
        c = sim.contacts
        force = c.impulse[:, 0] / sim.dt if c.n else np.zeros(0)
        keep = force > 0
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
        fr["contact_bonded"].append((c.bond[keep] >= 0).astype(np.uint8))

    def datasets(self, scene: RunScene) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k, v in self.steps.items():
            dtype = bool if k == "converged" else (np.int32 if k in (
                "sweeps", "n_contacts", "n_bonds", "n_submerged", "n_weakened") else float)
            out[f"series/{k}"] = np.asarray(v, dtype)
        for name, d in self.lines.items():
            for k, v in d.items():
                out[f"series/lines/{name}/{k}"] = (np.asarray(v, float).reshape(-1, 2)
                                                   if k == "force" else np.asarray(v, float))
        fr = self.frames
        for k in ("time", "position", "rotation", "velocity", "spin", "displacement",
                  "submerged", "weakened", "water_level"):
            out[f"frames/{k}"] = np.asarray(fr[k])
        counts = [len(a) for a in fr["contact_disk"]]
        out["frames/contact_offset"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for k in ("contact_disk", "contact_other", "contact_normal_force", "contact_bonded"):
            out[f"frames/{k}"] = np.concatenate(fr[k]) if fr[k] else np.zeros(0)
        out["frames/contact_end"] = (np.concatenate(fr["contact_end"]) if fr["contact_end"]
                                     else np.zeros((0, 2)))
        return out
