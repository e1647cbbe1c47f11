"""Erosion: the disks inside a window moving along a line are removed (SPEC §6 step 2, thesis 5.1:
"les particules à l'intérieur d'une fenêtre mobile peuvent être supprimées du modèle").

The window is a band along a named polyline: arc length s ∈ [s₀(t), s₀(t) + width] from the
line's first point, and offset from the line o ∈ [0, thickness] on its left side (the side of
the segments' left normal, where the disks rest; ``side="both"``: |o| ≤ thickness). Its start
moves at a constant speed: s₀(t) = start + speed·(t − start_time), until it passes the line's end
(the window is then clipped to the line and erosion stops once s₀ > length). A disk is inside when
its *centre* is: its arc length and offset are those of its closest point on the polyline.

It is not a load (removal changes the arrays the loads fill): call it between steps, e.g.
``sim.run(..., callback=erosion)`` or ``erosion(sim)`` after each ``sim.step()``.
"""

from __future__ import annotations

import numpy as np

from slidesim.errors import InputError, did_you_mean
from slidesim.loads.base import Trigger


def line_coordinates(points: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arc length s (m) of the closest point on the polyline and signed offset o (m, positive
    on the left of the local segment) of each point of xy (k, 2)."""
    pts = np.asarray(points, float)
    xy = np.asarray(xy, float).reshape(-1, 2)
    a, b = pts[:-1], pts[1:]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    start = np.concatenate([[0.0], np.cumsum(length)[:-1]])
    rel = xy[:, None, :] - a[None, :, :]                      # (k, ns, 2)
    u = np.clip(np.einsum("kij,ij->ki", rel, d) / length**2, 0.0, 1.0)
    closest = a[None] + u[..., None] * d[None]
    dist = np.linalg.norm(xy[:, None, :] - closest, axis=2)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(xy))
    s = start[best] + u[rows, best] * length[best]
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / length[:, None]
    o = np.einsum("ki,ki->k", rel[rows, best], normal[best])
    return s, o


def case_thickness(case) -> float:
    """The band a case's erosion window reaches from its line (m): the largest grain diameter,
    so that it erodes the grains that touch the line (the case has no thickness field)."""
    return max(m.grains.d_max_m for m in case.materials.values())


class ErosionWindow:
    """A window moving along a line that removes the disks whose centres enter it.

    Args:
        points: (k, 2) m, the polyline the window moves along (e.g. the section's
            ``section.line(name).points`` or the simulation's line).
        width: m, length of the window along the line.
        thickness: m, extent normal to the line.
        speed: m/s, speed of the window along the line (≥ 0).
        start: m, arc length of the window's start at ``start_time``.
        start_time: s, simulation time when it starts moving (no removal before).
        side: "left" (offset in [0, thickness]) or "both".

    Attributes: ``removed_total``; ``history`` a list of (t, removed count) per call that removed
    disks.
    """

    def __init__(self, points, width: float, thickness: float, speed: float, start: float = 0.0,
                 start_time: float = 0.0, side: str = "left"):
        pts = np.asarray(points, float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise InputError("erosion: the line needs ≥ 2 (x, y) points")
        if not (width > 0 and thickness > 0 and speed >= 0 and start >= 0):
            raise InputError("erosion: need width > 0 m, thickness > 0 m, speed ≥ 0 m/s, start ≥ 0 m")
        if side not in ("left", "both"):
            raise InputError("erosion: side must be 'left' or 'both'")
        self.points = pts
        self.length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        self.width, self.thickness = float(width), float(thickness)
        self.speed, self.start, self.start_time = float(speed), float(start), float(start_time)
        self.side = side
        self.removed_total = 0
        self.history: list[tuple[float, int]] = []

    @classmethod
    def from_case(cls, case, section, thickness: float, start_time: float = 0.0,
                  side: str = "left") -> "ErosionWindow":
        """From ``triggers.erosion`` of ``case``, along its line in ``section`` (the case's
        :class:`~slidesim.scene.crosssection.CrossSection`); the case has no thickness field,
        so it is an argument (m, e.g. the largest grain diameter, to erode the grains that
        touch the line)."""
        spec = case.triggers.erosion
        if spec is None:
            raise InputError("the case has no triggers.erosion")
        points = section.line(spec.line).points
        return cls(points, spec.window_m, thickness, spec.speed_m_s, spec.start_m, start_time, side)

    def window(self, t: float) -> tuple[float, float] | None:
        """(s_start, s_end) m of the window at time t, or None (not started, or past the end)."""
        if t < self.start_time:
            return None
        s0 = self.start + self.speed * (t - self.start_time)
        if s0 > self.length:
            return None
        return s0, min(s0 + self.width, self.length)

    def inside(self, sim, t: float | None = None) -> np.ndarray:
        """(n,) bool, disks whose centres are inside the window at time t (default sim.t)."""
        w = self.window(sim.t if t is None else t)
        if w is None or sim.disks.n == 0:
            return np.zeros(sim.disks.n, bool)
        s, o = line_coordinates(self.points, sim.disks.x)
        across = (o >= 0) & (o <= self.thickness) if self.side == "left" else np.abs(o) <= self.thickness
        return (s >= w[0]) & (s <= w[1]) & across

    def __call__(self, sim, t: float | None = None) -> int:
        """Remove the disks inside the window now; returns how many."""
        t = sim.t if t is None else t
        mask = self.inside(sim, t)
        n = sim.remove_disks(mask) if mask.any() else 0
        if n:
            self.removed_total += n
            self.history.append((float(t), n))
        return n


class ErosionTrigger(Trigger):
    """``triggers.erosion``: an :class:`ErosionWindow`, a hook the run calls before each step
    (band: :func:`case_thickness`); finished when the window has passed the line's end."""

    name = "erosion"

    def check(self, case, section, spec):
        """The window's line exists, and (with the section's geometry) sweeps some domain."""
        lines = case.line_roles
        if spec.line not in lines:
            return [("triggers.erosion.line", f"unknown name '{spec.line}' in "
                     f"triggers.erosion.line; known lines: {', '.join(lines) or '(none)'}",
                     f"use a line of the section{did_you_mean(spec.line, list(lines))}")]
        if section is None:
            return []
        return _reach_problems(case, section, spec)

    def install(self, case, section, spec, sim, start_time, installed):
        window = ErosionWindow.from_case(case, section, thickness=case_thickness(case),
                                         start_time=start_time)
        installed.hooks.append(window)
        return window

    def end_time(self, case, section, spec):
        pts = np.asarray(section.line(spec.line).points, float)
        length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        return max(0.0, length - spec.start_m) / spec.speed_m_s


def _reach_problems(case, section, spec) -> list[tuple[str, str, str]]:
    """The erosion window must sweep some granular domain of ``section``, or it would remove
    nothing."""
    import shapely
    from shapely import ops

    line = shapely.LineString(section.line(spec.line).points)
    if spec.start_m >= line.length:
        return [("triggers.erosion.start_m", f"{spec.start_m:g} m is beyond the end of line "
                 f"'{spec.line}' ({line.length:.6g} m long): the window would remove nothing",
                 f"give start_m < {line.length:.6g} m")]
    thickness = case_thickness(case)  # the band the run's window erodes
    swept = shapely.buffer(ops.substring(line, spec.start_m, line.length), thickness,
                           single_sided=True)
    domains = shapely.union_all([d.polygon for d in section.domains])
    if shapely.intersection(swept, domains).area <= 1e-3 * thickness**2:  # slivers along an edge
        return [("triggers.erosion", f"the window along '{spec.line}' from {spec.start_m:g} m "
                 f"sweeps no domain (it removes disks within {thickness:g} m on the line's left "
                 "side): it would remove nothing", "choose a line the domains rest on, or a "
                 "start_m before the grains")]
    return []
