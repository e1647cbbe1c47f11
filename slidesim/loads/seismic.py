"""Seismic base acceleration of the section (SPEC §6 step 2, thesis 5.1: "un accélérogramme peut
être utilisé pour imposer une secousse sismique à la boîte").

The box (the named lines) is rigid and fixed in the simulation frame; the simulation frame is the
frame of the box, which moves with the ground acceleration a_base(t). In that non-inertial frame
every disk feels the inertial (d'Alembert) body force

    F_i = −m_i a_base(t),     a_base(t) = scale · (a_x(t'), a_y(t')),  t' = t − start_time,

applied at its centre (no torque). Sign convention: a_x > 0 is the ground accelerating towards
+x (the slide direction of the bundled section), which pushes the disks towards −x relative to
the box; a_y > 0 is the ground accelerating upwards (the disks are pressed down, like a larger
gravity). The record is linearly interpolated in time and is zero outside [t_first, t_last].

Accelerogram file: CSV with three columns t (s), a_x (m/s²), a_y (m/s²); comma, semicolon,
tab or blank separated; an optional header line (any line that does not parse as numbers is
skipped, as are lines starting with '#'); times strictly increasing.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from slidesim.errors import InputError
from slidesim.loads.base import Trigger

_SPLIT = re.compile(r"[,;\s]+")


def read_accelerogram(path) -> np.ndarray:
    """(k, 3) array of (t s, a_x m/s², a_y m/s²) from a CSV file (see the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"accelerogram {path}: file not found")
    try:
        text_lines = path.read_bytes().decode("utf-8-sig").splitlines()
    except OSError as exc:
        raise InputError(f"accelerogram {path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"accelerogram {path}: not a text file (UTF-8 CSV expected)") from None
    rows = []
    for lineno, line in enumerate(text_lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f for f in _SPLIT.split(text) if f]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if rows:
                raise InputError(f"accelerogram {path}, line {lineno}: {text!r} is not three "
                                 "numbers t, a_x, a_y") from None
            continue  # a header line
        if len(values) != 3:
            raise InputError(f"accelerogram {path}, line {lineno}: {len(values)} columns; "
                             "expected t, a_x, a_y")
        rows.append(values)
    if not rows:
        raise InputError(f"accelerogram {path}: no data rows (columns t, a_x, a_y)")
    data = np.asarray(rows, float)
    if np.any(np.diff(data[:, 0]) <= 0):
        raise InputError(f"accelerogram {path}: times must increase strictly")
    if not np.all(np.isfinite(data)):
        raise InputError(f"accelerogram {path}: non-finite values")
    return data


class SeismicLoad:
    """Inertial force −m a_base(t) on every disk (a :class:`~slidesim.loads.base.Load`).

    Args:
        record: (k, 3) array (t, a_x, a_y), or a path to an accelerogram CSV.
        scale: factor on the accelerations.
        start_time: s, simulation time of the record's t = 0.
    """

    def __init__(self, record, scale: float = 1.0, start_time: float = 0.0):
        data = read_accelerogram(record) if isinstance(record, (str, Path)) else np.asarray(record, float)
        if data.ndim != 2 or data.shape[1] != 3 or len(data) == 0:
            raise InputError("seismic record: need a (k, 3) array of t, a_x, a_y")
        if np.any(np.diff(data[:, 0]) <= 0):
            raise InputError("seismic record: times must increase strictly")
        self.t = data[:, 0].copy()
        self.a = data[:, 1:].copy()
        self.scale = float(scale)
        self.start_time = float(start_time)

    @classmethod
    def from_case(cls, case, start_time: float = 0.0) -> "SeismicLoad":
        spec = case.triggers.seismic
        if spec is None:
            raise InputError("the case has no triggers.seismic")
        return cls(case.path_of(spec.accelerogram), spec.scale, start_time + spec.start_s)

    def acceleration(self, t: float) -> np.ndarray:
        """(2,) m/s², a_base at simulation time t (scaled, interpolated, 0 outside)."""
        tau = t - self.start_time
        if tau < self.t[0] or tau > self.t[-1]:
            return np.zeros(2)
        return self.scale * np.array([np.interp(tau, self.t, self.a[:, 0]),
                                      np.interp(tau, self.t, self.a[:, 1])])

    def apply(self, sim, t, force, torque):
        a = self.acceleration(t)
        if a[0] or a[1]:
            force -= sim.disks.mass[:, None] * a[None, :]


class SeismicTrigger(Trigger):
    """``triggers.seismic``: a :class:`SeismicLoad`; finished at the record's last time. An
    adaptive run steps no longer than the record's shortest sampling interval."""

    name = "seismic"

    def check(self, case, section, spec):
        """The accelerogram exists and :func:`read_accelerogram` (the run's parser) reads it,
        so that what check accepts, run reads."""
        path = case.path_of(spec.accelerogram)
        if not path.is_file():
            return [("triggers.seismic.accelerogram", f"file not found: {path}",
                     "give a CSV (t, a_x, a_y) relative to the case file")]
        try:
            read_accelerogram(path)
        except InputError as exc:
            return [("triggers.seismic.accelerogram", str(exc),
                     "give rows of three numbers t (s), a_x, a_y (m/s²), times increasing; "
                     "separators , ; or blanks")]
        return []

    def install(self, case, section, spec, sim, start_time, installed):
        load = SeismicLoad.from_case(case, start_time=start_time)
        sim.add_load(load)
        return load

    def end_time(self, case, section, spec):
        rows = read_accelerogram(case.path_of(spec.accelerogram))  # check's parser
        return spec.start_s + float(rows[-1, 0])

    def longest_step(self, case, spec):
        record_t = read_accelerogram(case.path_of(spec.accelerogram))[:, 0]
        return float(np.min(np.diff(record_t))) if len(record_t) > 1 else None
