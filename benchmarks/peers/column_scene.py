"""The column-collapse scene as plain data, shared by the slidesim, YADE and Siconos scripts.

numpy only: the YADE and Siconos scripts run under Debian's system Python, which has neither
slidesim nor its virtual environment. One ``.npz`` file (no pickle) holds one settled packing:

- ``x``: (n, 2) m, disk centres; ``r``: (n,) m, radii; ``density``: () kg/m³ (2D: the mass
  of a disk is ρ π r² per metre of thickness, its inertia m r²/2);
- ``lines``: (k, 2, 2) m, the box after the release, each line from ``lines[i, 0]`` to
  ``lines[i, 1]``; ``line_names``: (k,) str (``floor``, ``left``);
- ``mu``, ``restitution``, ``gravity`` (m/s², positive), ``dt`` (slidesim's step, s),
  ``width`` (m, where the gate stood), ``front_times`` (s after the release).

The measures every code reports, computed the same way from positions:
:func:`front` (the largest x + r) and :func:`max_overlap` (the largest disk–disk or
disk–line overlap).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

KEYS = ("x", "r", "density", "lines", "line_names", "mu", "restitution", "gravity", "dt",
        "width", "front_times")


def write_packing(path, x, r, lines: dict, width: float, density: float = 2600.0,
                  mu: float = 0.3, restitution: float = 0.0, gravity: float = 9.81,
                  dt: float = 2e-3, front_times=(1.0, 2.0, 3.0, 4.0)) -> Path:
    """Write one packing; ``lines`` maps a name to its two end points ((x0, y0), (x1, y1))."""
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    r = np.asarray(r, dtype=float).reshape(-1)
    if len(x) != len(r):
        raise ValueError(f"write_packing: {len(x)} centres but {len(r)} radii")
    names = list(lines)
    ends = np.array([np.asarray(lines[name], dtype=float).reshape(2, 2) for name in names])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        np.savez(f, x=x, r=r, density=np.float64(density), lines=ends,
                 line_names=np.array(names, dtype=str), mu=np.float64(mu),
                 restitution=np.float64(restitution), gravity=np.float64(gravity),
                 dt=np.float64(dt), width=np.float64(width),
                 front_times=np.asarray(front_times, dtype=float))
    return path


def read_packing(path) -> dict:
    """One packing as a dict of arrays and floats (the keys of :data:`KEYS`)."""
    with np.load(path, allow_pickle=False) as data:
        missing = [k for k in KEYS if k not in data.files]
        if missing:
            raise ValueError(f"{path}: missing {', '.join(missing)}")
        out = {k: data[k] for k in KEYS}
    for k in ("density", "mu", "restitution", "gravity", "dt", "width"):
        out[k] = float(out[k])
    out["line_names"] = [str(s) for s in out["line_names"]]
    return out


def front(x, r) -> float:
    """The collapse front, m: the largest x + r."""
    return float(np.max(np.asarray(x)[:, 0] + np.asarray(r)))


def disk_pairs(x, r, cutoff: float = 0.0):
    """Index pairs (i < j) of the disks whose gap is below ``cutoff`` m (sort and sweep in x)."""
    x = np.asarray(x, dtype=float)
    r = np.asarray(r, dtype=float)
    order = np.argsort(x[:, 0], kind="stable")
    xs = x[order, 0]
    reach = 2.0 * float(r.max()) + cutoff
    end = np.searchsorted(xs, xs + reach, side="right")
    start = np.arange(len(xs)) + 1
    count = np.maximum(end - start, 0)
    first = np.repeat(np.arange(len(xs)), count)
    offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    second = np.repeat(start, count) + offset
    i, j = order[first], order[second]
    gap = np.hypot(*(x[i] - x[j]).T) - r[i] - r[j]
    keep = gap < cutoff
    return np.minimum(i[keep], j[keep]), np.maximum(i[keep], j[keep]), gap[keep]


def line_gaps(x, r, lines):
    """(n, k) m: each disk's gap to each line segment (distance to the segment − r)."""
    x = np.asarray(x, dtype=float)
    lines = np.asarray(lines, dtype=float).reshape(-1, 2, 2)
    a, b = lines[:, 0], lines[:, 1]
    ab = b - a
    t = np.einsum("nkd,kd->nk", x[:, None, :] - a[None], ab) / np.einsum("kd,kd->k", ab, ab)
    closest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.linalg.norm(x[:, None, :] - closest, axis=2) - np.asarray(r)[:, None]


def max_overlap(x, r, lines=None) -> float:
    """The largest overlap, m, between two disks or (with ``lines``) a disk and a line; 0 if
    nothing overlaps."""
    _, _, gap = disk_pairs(x, r)
    worst = float(-gap.min()) if len(gap) else 0.0
    if lines is not None and len(lines):
        worst = max(worst, float(-line_gaps(x, r, lines).min()))
    return max(worst, 0.0)


class Recorder:
    """Fronts at the ``front_times`` and the largest overlap over the samples of one run.

    ``sample(t, x, r)`` is called by a code's loop at its own pace (every step or every few);
    a front is taken at the first sample with t ≥ T − tol. The CPU time spent in the samples
    is kept in ``cpu_s`` so that a run can report its time without the measurement."""

    def __init__(self, packing: dict, tol: float):
        import time

        self._clock = time.process_time
        self.lines = packing["lines"]
        self.times = [float(t) for t in packing["front_times"]]
        self.tol = tol
        self.fronts: list = []
        self.front_times: list = []
        self.worst = 0.0
        self.samples = 0
        self.cpu_s = 0.0

    def sample(self, t, x, r, overlap: bool = True):
        t0 = self._clock()
        if overlap:
            self.worst = max(self.worst, max_overlap(x, r, self.lines))
            self.samples += 1
        while len(self.fronts) < len(self.times) and t >= self.times[len(self.fronts)] - self.tol:
            self.fronts.append(front(x, r))
            self.front_times.append(float(t))
        self.cpu_s += self._clock() - t0

    def due(self, t) -> bool:
        """Whether a front time falls at t (within the tolerance)."""
        n = len(self.fronts)
        return n < len(self.times) and t >= self.times[n] - self.tol
