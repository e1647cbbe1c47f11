"""Calibration tables: sweeps of biaxial series on Dask and the inverse look-up (SPEC §5).

A **calibration table** maps contact parameters (μ_s, μ_r, σ_a) to the macroscopic strength of
the simulated material (φ*_P, φ*_R, c, ψ, A*), each point one biaxial series
(:func:`slidesim.labtests.biaxial.run_series`) at the pressures and protocol of a sweep spec.
Its inverse (:func:`calibrate`) answers "which contact parameters give a material with the φ*
and c of my rock?".

- :class:`SweepSpec` — the YAML sweep spec (pydantic, unknown keys are errors).
- :func:`run_sweep` — one task per grid point on a Dask cluster (a ``LocalCluster`` by default,
  a scheduler address for a real cluster, or dask's synchronous scheduler in-process); the table
  file is rewritten atomically (temp file + ``os.replace``) after every finished point, and a
  rerun skips the points already stored (keyed by the parameters, pressures and protocol,
  seeds included: every point is deterministic).
- :func:`calibrate` — multilinear interpolation of the table over its (μ_s, μ_r, σ_a) grid,
  a weighted least-squares inverse, the nearest measured points and extrapolation warnings.

The table is a JSON file (format ``slidesim-calibration-table``, version 1), documented in
docs/calibration.md.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

from slidesim.strict_types import Integer, Number

TABLE_FORMAT = "slidesim-calibration-table"
TABLE_VERSION = 1
PARAMETERS = ("mu_s", "mu_r", "sigma_a_pa")
QUANTITIES = ("phi_peak_deg", "phi_res_deg", "cohesion_pa", "dilatancy_deg", "adhesion_pa")
UNITS = {"mu_s": "1", "mu_r": "1", "sigma_a_pa": "N/m", "phi_peak_deg": "deg",
         "phi_res_deg": "deg", "cohesion_pa": "N/m", "cohesion_res_pa": "N/m",
         "dilatancy_deg": "deg", "adhesion_pa": "N/m", "wall_time_s": "s"}
# the bundled default table of `slidesim calibrate` (in a source checkout)
DEFAULT_TABLE = Path(__file__).resolve().parents[1] / "calibration" / "table_small.json"
# matching tolerances of the inverse: the accuracy budget of docs/labtests.md (1°, 10 % of c)
PHI_TOLERANCE_DEG = 1.0
COHESION_REL_TOLERANCE = 0.10
COHESION_ABS_TOLERANCE = 5e3  # N/m, floor for targets c ≈ 0
# A* ≈ β σ_a (SPEC §5, 3.15): the thesis' β; the table's own fit is preferred when it has σ_a > 0
THESIS_BETA = 1.4


class SpecError(ValueError):
    """A sweep spec or a table that cannot be used; the message names the field."""


# ------------------------------------------------------------------------------- sweep spec
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Protocol(_Strict):
    """The biaxial protocol of every point (docs/labtests.md, "Reduced protocol")."""

    n_disks: Integer = Field(400, ge=20, description="disks per sample")
    seeds: list[int] = Field([1], min_length=1, description="one sample and series per seed; "
                             "the point's values are the means over the seeds")
    d_min_m: Number = Field(1.0, gt=0, description="smallest diameter, m")
    d_max_m: Number = Field(4.0, gt=0, description="largest diameter, m")
    aspect: Number = Field(2.0, gt=0, description="sample height / width")
    dt_s: Number = Field(5e-3, gt=0, description="time step at p = 1 MN/m, s (scaled by √(1 MN/m / p))")
    tolerance: Number = Field(1e-3, gt=0, description="Gauss–Seidel tolerance")
    max_sweeps: Integer = Field(200, ge=1, description="Gauss–Seidel sweeps per step at most")
    strain_max: Number = Field(0.10, gt=0, le=0.5, description="stop each test at this ε1")
    inertial_target: Number = Field(4e-3, gt=0, description="inertial number of the loading")
    membrane: Literal["envelope", "column"] = Field(
        "envelope", description="lateral membrane: 'envelope' (pressure on the sample's outer "
        "surface, the default) or 'column' (the thesis' column of disks; fails at μ_s → 0). "
        "Tables made before this field (e.g. the bundled table_small.json) used 'column'")

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, v):
        if len(set(v)) != len(v):
            raise ValueError("seeds must be distinct")
        return v

    def settings(self):
        from slidesim.labtests.biaxial import BiaxialSettings

        return BiaxialSettings(dt=self.dt_s, tolerance=self.tolerance,
                               max_sweeps=self.max_sweeps, strain_max=self.strain_max,
                               inertial_target=self.inertial_target, membrane=self.membrane)


def _grid(values, name, lower=0.0):
    if len(set(values)) != len(values):
        raise ValueError(f"{name}: values must be distinct")
    if any(v < lower for v in values):
        raise ValueError(f"{name}: values must be ≥ {lower:g}")
    return sorted(values)


class SweepSpec(_Strict):
    """The grid (μ_s × μ_r × σ_a) and the biaxial series run at every point."""

    mu_s: list[Number] = Field(min_length=1, description="sliding friction coefficients")
    mu_r: list[Number] = Field(min_length=1, description="rolling friction coefficients")
    sigma_a_pa: list[Number] = Field(min_length=1, description="adhesions σ_a, N/m")
    pressures_pa: list[Number] = Field(min_length=2, description="confining pressures, N/m (≥ 2 "
                                      "for an envelope)")
    protocol: Protocol = Field(default_factory=Protocol)

    @field_validator("mu_s", "mu_r", "sigma_a_pa")
    @classmethod
    def _parameter_grid(cls, v, info: ValidationInfo):
        return _grid(v, info.field_name)

    @field_validator("pressures_pa")
    @classmethod
    def _pressures(cls, v):
        if any(p <= 0 for p in v):
            raise ValueError("pressures must be > 0 N/m")
        return _grid(v, "pressures_pa")

    def points(self) -> list[dict]:
        """The grid points as dicts, μ_s varying fastest, then μ_r, then σ_a."""
        return [{"mu_s": a, "mu_r": b, "sigma_a_pa": c}
                for c in self.sigma_a_pa for b in self.mu_r for a in self.mu_s]


def _format_errors(exc: ValidationError, source: str) -> str:
    lines = []
    for err in exc.errors():
        where = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (allowed: see docs/calibration.md)"
        lines.append(f"{source}: {where}: {msg}")
    return "\n".join(lines)


def parse_spec(data, source: str = "spec") -> SweepSpec:
    """Validate a sweep spec given as a dict; :class:`SpecError` names every bad field."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: a sweep spec is a mapping (mu_s, mu_r, sigma_a_pa, "
                        f"pressures_pa, protocol), got {type(data).__name__}")
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise SpecError(_format_errors(exc, source)) from None


def load_spec(path) -> SweepSpec:
    """Read and validate a YAML sweep spec (:func:`slidesim.yaml_input.load_yaml`)."""
    from slidesim.yaml_input import YamlInputError, load_yaml

    path = Path(path)
    try:
        data = load_yaml(path.read_bytes().decode("utf-8-sig"))
    except (OSError, UnicodeDecodeError, YamlInputError) as exc:
        raise SpecError(f"{path}: {exc}") from None
    return parse_spec(data, str(path))


# -------------------------------------------------------------------------------- the table
def point_key(point: dict, pressures, protocol: Protocol) -> str:
    """Stable key of one table point: a hash of its parameters, pressures and protocol (the
    seeds included), so a rerun of the same spec finds it and a changed protocol does not."""
    canon = {"point": {k: float(point[k]) for k in PARAMETERS},
             "pressures_pa": [float(p) for p in pressures],
             "protocol": protocol.model_dump()}
    text = json.dumps(canon, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def empty_table(description: str = "") -> dict:
    return {"format": TABLE_FORMAT, "version": TABLE_VERSION, "description": description,
            "units": UNITS, "points": []}


def load_table(path) -> dict:
    """Read a table file; a missing file is an empty table."""
    path = Path(path)
    if not path.exists():
        return empty_table()
    try:
        table = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SpecError(f"{path}: not a readable calibration table ({exc})") from None
    if table.get("format") != TABLE_FORMAT or table.get("version") != TABLE_VERSION:
        raise SpecError(f"{path}: not a {TABLE_FORMAT} version {TABLE_VERSION} file")
    return table


def write_table_atomic(table: dict, path) -> None:
    """Write the table atomically (:mod:`slidesim.io.atomic`): a reader (or an interrupted
    sweep) never sees a half-written table."""
    from slidesim.io.atomic import write_text
    from slidesim.io.finite_json import finite

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(finite(table), indent=1, allow_nan=False)
    write_text(path, text)


# --------------------------------------------------------------------------- one grid point
@functools.lru_cache(maxsize=8)
def _sample(n: int, seed: int, aspect: float, d_min: float, d_max: float):
    """Per-process cache of relaxed samples: a worker running several points of one seed
    prepares its sample once (the sample depends only on these arguments)."""
    from slidesim.labtests.sample import make_sample

    return make_sample(n, aspect=aspect, d_min=d_min, d_max=d_max, seed=seed)


def run_point(point: dict, pressures, protocol: Protocol) -> dict:
    """One table row: a biaxial series per seed at ``point`` and their mean.

    Errors (``errors``, same units as the values): with one seed the 95 % half-widths of the
    envelope fit (Student's t over the circles), with several the 95 % half-widths over the
    seeds. A failed series gives a row with ``failed`` (the reason) and no values.
    """
    from slidesim.labtests.biaxial import average_over_seeds, run_series

    start = time.perf_counter()
    row = {"key": point_key(point, pressures, protocol), **{k: float(point[k]) for k in PARAMETERS},
           "pressures_pa": [float(p) for p in pressures], "protocol": protocol.model_dump()}
    summaries, caught = [], []
    try:
        for seed in protocol.seeds:
            sample = _sample(protocol.n_disks, seed, protocol.aspect, protocol.d_min_m,
                             protocol.d_max_m)
            with warnings.catch_warnings(record=True) as w:
                warnings.simplefilter("always", RuntimeWarning)
                series = run_series(sample, pressures, point["mu_s"], point["mu_r"],
                                    point["sigma_a_pa"], protocol.settings())
            caught += [f"seed {seed}: {m.message}" for m in w]
            s = series.summary()
            s["nonconverged_steps"] = int(sum(t["nonconverged_steps"] for t in s["tests"]))
            s["n_steps"] = int(sum(t["n_steps"] for t in s["tests"]))
            summaries.append(s)
    except Exception as exc:  # noqa: BLE001 — recorded, not hidden: the table says which failed
        row.update(failed=f"{type(exc).__name__}: {exc}", wall_time_s=time.perf_counter() - start)
        return row
    avg = average_over_seeds(summaries, keys=("phi_peak_deg", "phi_res_deg", "cohesion_peak_pa",
                                              "cohesion_res_pa", "dilatancy_deg", "adhesion_pa"))
    rename = {"cohesion_peak_pa": "cohesion_pa"}
    values = {rename.get(k, k): v for k, v in avg.mean.items()}
    if len(summaries) == 1:
        pk, rs = summaries[0]["peak_envelope"], summaries[0]["residual_envelope"]
        errors = {"phi_peak_deg": pk["phi_ci95_deg"], "cohesion_pa": pk["cohesion_ci95"],
                  "phi_res_deg": rs["phi_ci95_deg"], "cohesion_res_pa": rs["cohesion_ci95"]}
        error_kind = "envelope fit, 95 % half-width (Student's t over the circles)"
    else:
        errors = {rename.get(k, k): v for k, v in avg.ci95.items()}
        error_kind = f"95 % half-width over {len(summaries)} seeds (Student's t)"
    row.update(values)
    row.update(
        errors=errors, error_kind=error_kind,
        per_seed={rename.get(k, k): v for k, v in avg.values.items()},
        inertial_number_max=max(s["inertial_number_max"] for s in summaries),
        nonconverged_steps=sum(s["nonconverged_steps"] for s in summaries),
        n_steps=sum(s["n_steps"] for s in summaries),
        sample_solid_fraction=[s["sample_solid_fraction"] for s in summaries],
        warnings=caught, wall_time_s=time.perf_counter() - start)
    return row


# --------------------------------------------------------------------------------- the sweep
@dataclass
class SweepReport:
    """What a sweep did: points in the spec, skipped (already in the table), run, failed."""

    out: str
    n_points: int
    skipped: int
    computed: int
    failed: int
    wall_time_s: float
    scheduler: str
    rows: list = field(default_factory=list, repr=False)

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("rows")
        return d


def pending_points(spec: SweepSpec, table: dict, retry_failed: bool = False) -> list[dict]:
    """The spec's points whose key is not in the table (or is stored as failed, with
    ``retry_failed``)."""
    done = {r["key"] for r in table["points"] if retry_failed is False or "failed" not in r}
    return [p for p in spec.points() if point_key(p, spec.pressures_pa, spec.protocol) not in done]


def run_sweep(spec: SweepSpec, out, scheduler: str | None = None, n_workers: int | None = None,
              retry_failed: bool = False, progress=None, description: str = "") -> SweepReport:
    """Compute the missing points of ``spec`` into the table file ``out``.

    scheduler: None — a ``distributed.LocalCluster`` (``n_workers`` processes, default the CPU
    count, one thread each); ``"synchronous"`` — dask's synchronous scheduler in this process
    (tests, debugging); any other string — the address of a running scheduler
    (``distributed.Client(address)``). ``progress(row, done, total)`` is called as points
    finish. The table is written after every point, so an interrupted sweep loses at most the
    points in flight.
    """
    start = time.perf_counter()
    out = Path(out)
    table = load_table(out)
    if description and not table.get("description"):
        table["description"] = description
    todo = pending_points(spec, table, retry_failed)
    n_points = len(spec.points())
    rows = []

    def store(row):
        table["points"] = [r for r in table["points"] if r["key"] != row["key"]] + [row]
        write_table_atomic(table, out)
        rows.append(row)
        if progress is not None:
            progress(row, len(rows), len(todo))

    label = "none (nothing to compute)" if not todo else (scheduler or "LocalCluster")
    if todo:
        try:
            import dask  # noqa: F401 — the optional extra `dask`
            import distributed  # noqa: F401
        except ImportError:
            from slidesim.errors import InputError

            raise InputError("sweeps run on Dask, which is not installed: pip install "
                             "'slidesim[dask]'") from None
        if scheduler == "synchronous":
            import dask

            for p in todo:
                store(dask.delayed(run_point)(p, spec.pressures_pa, spec.protocol)
                      .compute(scheduler="synchronous"))
        else:
            from distributed import Client, LocalCluster, as_completed

            cluster = None
            if scheduler is None:
                workers = n_workers or min(os.cpu_count() or 1, len(todo))
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")  # any free port
                client = Client(cluster)
                label = f"LocalCluster({workers} workers × 1 thread)"
            else:
                client = Client(scheduler)
            try:
                futures = [client.submit(run_point, p, spec.pressures_pa, spec.protocol,
                                         key=f"calibration-point-{point_key(p, spec.pressures_pa, spec.protocol)}",
                                         pure=False)
                           for p in todo]
                for fut in as_completed(futures):
                    store(fut.result())
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    failed = sum("failed" in r for r in rows)
    return SweepReport(str(out), n_points, n_points - len(todo), len(rows), failed,
                       time.perf_counter() - start, label, rows)


# --------------------------------------------------------------------------- inverse look-up
class CalibrationWarning(UserWarning):
    """The target lies outside what the table covers (extrapolation) or is not matched."""


@dataclass
class CalibrationResult:
    """The inverse of a table for one target.

    parameters: the chosen (μ_s, μ_r, σ_a); predicted: the interpolated values there; target;
    misfit: the weighted distance √Σ((pred − target)/tolerance)² (≤ 1: matched within
    1° / 10 %); nearest: the measured points closest to the target (their values, misfit and
    parameter distance to the choice); warnings: extrapolation and mismatch messages;
    relation: the σ_a of c = β σ_a tan φ*_P (SPEC §5) with the table's β; protocol: the
    pressures and protocol of the rows used (one protocol per look-up).
    """

    parameters: dict
    predicted: dict
    target: dict
    tolerances: dict
    misfit: float
    matched: bool
    nearest: list
    warnings: list
    ranges: dict
    relation: dict
    protocol: dict
    method: str

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class _TableModel:
    """Multilinear interpolation of each quantity over the table's rectilinear grid; an axis
    with a single value is held fixed."""

    axes: list          # per parameter, the sorted grid values
    values: dict        # quantity -> array of shape (len(axes[0]), len(axes[1]), len(axes[2]))
    rows: list          # the measured rows used
    n_protocols: int    # protocols in the table (only the one with most points is used)

    def free(self) -> list[int]:
        return [k for k, a in enumerate(self.axes) if len(a) > 1]

    def lower(self):
        return np.array([a[0] for a in self.axes])

    def upper(self):
        return np.array([a[-1] for a in self.axes])

    def predict(self, quantity: str, x: np.ndarray) -> np.ndarray:
        """x: (m, 3) parameters -> (m,) values (clipped to the grid's box)."""
        from scipy.interpolate import RegularGridInterpolator

        free = self.free()
        grid = self.values[quantity]
        index = tuple(slice(None) if k in free else 0 for k in range(3))
        interp = RegularGridInterpolator([self.axes[k] for k in free], grid[index],
                                         method="linear", bounds_error=False, fill_value=None)
        xs = np.clip(np.atleast_2d(x), self.lower(), self.upper())
        return interp(xs[:, free])


def _model(table: dict, quantities) -> _TableModel:
    rows = [r for r in table["points"] if "failed" not in r
            and all(r.get(q) is not None and math.isfinite(r[q]) for q in quantities)]
    if not rows:
        raise SpecError("the table has no successful points with " + ", ".join(quantities))
    # one protocol only (a table extended with another protocol holds several): the largest
    groups: dict = {}
    for r in rows:
        groups.setdefault(_protocol_id(r), []).append(r)
    rows = max(groups.values(), key=len)
    axes = [sorted({r[p] for r in rows}) for p in PARAMETERS]
    shape = tuple(len(a) for a in axes)
    values = {}
    for q in quantities:
        grid = np.full(shape, np.nan)
        for r in rows:
            idx = tuple(axes[k].index(r[p]) for k, p in enumerate(PARAMETERS))
            # several protocols at one point: their mean
            grid[idx] = r[q]
        if np.isnan(grid).any():
            missing = [tuple(axes[k][i] for k, i in enumerate(idx))
                       for idx in zip(*np.nonzero(np.isnan(grid)))]
            raise SpecError(f"the table is not a full (mu_s × mu_r × sigma_a) grid: no "
                            f"successful point at {missing[:3]} (run the sweep again with "
                            "--retry-failed, or remove those values from the spec)")
        values[q] = grid
    return _TableModel(axes, values, rows, len(groups))


def _protocol_id(row: dict) -> str:
    return json.dumps({"pressures_pa": row.get("pressures_pa"), "protocol": row.get("protocol")},
                      sort_keys=True)


def _beta(rows) -> float | None:
    """β of A* ≈ β σ_a (3.15), least squares through the origin over the points with σ_a > 0."""
    pts = [(r["sigma_a_pa"], r["adhesion_pa"]) for r in rows
           if r["sigma_a_pa"] > 0 and r.get("adhesion_pa") is not None]
    if not pts:
        return None
    s, a = np.array(pts).T
    return float(np.dot(s, a) / np.dot(s, s))


def calibrate(table: dict, phi_peak_deg: float, cohesion_pa: float,
              phi_res_deg: float | None = None, n_nearest: int = 3,
              grid_points: int = 41) -> CalibrationResult:
    """Contact parameters (μ_s, μ_r, σ_a) whose interpolated (φ*_P, c [, φ*_R]) match the target.

    Method (docs/calibration.md): each quantity is interpolated multilinearly over the table's
    (μ_s, μ_r, σ_a) grid; the misfit J(x) = Σ ((pred_q(x) − target_q)/tol_q)² with tol = 1° for
    the angles and max(10 % c, 5 kN/m) for c is minimised over the grid's box, first on a dense
    ``grid_points``³ lattice, then polished (bounded Powell). With two targets and three
    parameters the solutions form a curve: a small penalty 1e-3 ‖x − x₀‖² (coordinates scaled to
    [0, 1] over the box) picks the one closest to the measured point x₀ of least misfit, i.e. the
    solution best supported by data. Targets outside the range the table covers warn
    (:class:`CalibrationWarning`) and name the parameter to extend; c = β σ_a tan φ*_P (SPEC §5,
    with the table's β) gives the σ_a to try when c is out of range.
    """
    from scipy.optimize import minimize

    target = {"phi_peak_deg": float(phi_peak_deg), "cohesion_pa": float(cohesion_pa)}
    if phi_res_deg is not None:
        target["phi_res_deg"] = float(phi_res_deg)
    tol = {q: (max(COHESION_REL_TOLERANCE * abs(v), COHESION_ABS_TOLERANCE)
               if q == "cohesion_pa" else PHI_TOLERANCE_DEG) for q, v in target.items()}
    quantities = list(target)
    needed = sorted(set(quantities) | {"phi_peak_deg", "cohesion_pa", "adhesion_pa",
                                       "phi_res_deg"})
    model = _model(table, needed)
    lo, hi = model.lower(), model.upper()
    span = np.where(hi > lo, hi - lo, 1.0)
    free = model.free()

    def to_x(u):
        return lo + np.asarray(u) * span

    def misfit_terms(x):
        return np.stack([(model.predict(q, x) - target[q]) / tol[q] for q in quantities], axis=-1)

    # dense lattice over the box (unit coordinates)
    lattice_1d = [np.linspace(0, 1, grid_points) if k in free else np.zeros(1) for k in range(3)]
    u_grid = np.stack(np.meshgrid(*lattice_1d, indexing="ij"), axis=-1).reshape(-1, 3)
    x_grid = to_x(u_grid)
    j_grid = np.sum(misfit_terms(x_grid) ** 2, axis=1)
    measured = np.array([[r[p] for p in PARAMETERS] for r in model.rows])
    j_measured = np.sum(misfit_terms(measured) ** 2, axis=1)
    u0 = (measured[int(np.argmin(j_measured))] - lo) / span

    def objective(u_free):
        u = u0.copy()
        u[free] = u_free
        return float(np.sum(misfit_terms(to_x(u)[None]) ** 2)) + 1e-3 * float(np.sum((u - u0) ** 2))

    pen_grid = j_grid + 1e-3 * np.sum((u_grid - u0) ** 2, axis=1)
    best = u_grid[int(np.argmin(pen_grid))]
    if free:
        res = minimize(objective, best[free], method="Powell",
                       bounds=[(0.0, 1.0)] * len(free), options={"xtol": 1e-6, "ftol": 1e-10})
        if res.fun <= objective(best[free]):
            best = best.copy()
            best[free] = np.clip(res.x, 0, 1)
    x_best = to_x(best)
    predicted = {q: float(model.predict(q, x_best[None])[0]) for q in needed}
    misfit = float(math.sqrt(np.sum(misfit_terms(x_best[None]) ** 2)))
    parameters = dict(zip(PARAMETERS, map(float, x_best)))

    # ranges the table covers (over the interpolated box) and what to extend
    ranges, messages = {}, []
    # which parameter raises each quantity most: linear regression over the measured points
    u_meas = (measured - lo) / span
    design = np.column_stack([np.ones(len(u_meas)), u_meas[:, free]]) if free else None
    names = {"mu_s": "mu_s", "mu_r": "mu_r", "sigma_a_pa": "sigma_a"}
    for q in quantities:
        field_values = model.predict(q, x_grid)
        qmin, qmax = float(field_values.min()), float(field_values.max())
        ranges[q] = [qmin, qmax]
        if qmin <= target[q] <= qmax:
            continue
        direction = 1.0 if target[q] > qmax else -1.0
        hint = ""
        if design is not None and len(u_meas) > len(free):
            coef = np.linalg.lstsq(design, np.array([r[q] for r in model.rows]), rcond=None)[0][1:]
            k = int(np.argmax(direction * coef))
            if direction * coef[k] > 0:
                p = PARAMETERS[free[k]]
                bound = hi[free[k]] if coef[k] * direction > 0 else lo[free[k]]
                hint = (f"; extend {names[p]} {'above' if direction > 0 else 'below'} "
                        f"{bound:g} (it {'raises' if direction > 0 else 'lowers'} {q} most in "
                        "this table)")
        messages.append(f"target {q} = {target[q]:g} is outside the table's range "
                        f"[{qmin:.4g}, {qmax:.4g}]: extrapolation{hint}")
    matched = misfit <= 1.0
    if not matched and not messages:
        messages.append(f"no point of the table's box matches the target within the tolerance "
                        f"(misfit {misfit:.2f} > 1, tolerances {tol}): the quantities cannot be "
                        "reached together inside the table")

    beta = _beta(model.rows)
    relation = {"beta": beta, "beta_source": "table (A* = β σ_a through the origin)"}
    if beta is None or beta <= 0:
        beta = THESIS_BETA
        relation = {"beta": beta, "beta_source": "thesis (3.15): the table has no σ_a > 0"}
    tan_phi = math.tan(math.radians(target["phi_peak_deg"]))
    relation["sigma_a_pa"] = float(target["cohesion_pa"] / (beta * tan_phi)) if tan_phi > 0 else None
    relation["formula"] = "σ_a = c / (β tan φ*_P)  (A* ≈ β σ_a, c = A* tan φ*_P, SPEC §5)"
    if "cohesion_pa" in ranges and not (ranges["cohesion_pa"][0] <= target["cohesion_pa"]
                                        <= ranges["cohesion_pa"][1]) and relation["sigma_a_pa"]:
        messages.append(f"c = β σ_a tan φ*_P with β = {relation['beta']:.3g} suggests "
                        f"sigma_a ≈ {relation['sigma_a_pa']:.4g} N/m for the target")

    # the measured points closest to the target
    order = np.argsort(j_measured)[:n_nearest]
    nearest = []
    for i in order:
        r = model.rows[int(i)]
        nearest.append({**{p: r[p] for p in PARAMETERS},
                        **{q: r[q] for q in needed},
                        "errors": r.get("errors", {}),
                        "target_misfit": float(math.sqrt(j_measured[i])),
                        "parameter_distance": float(np.linalg.norm(
                            ((measured[i] - x_best) / span)[free])) if free else 0.0})
    if model.n_protocols > 1:
        messages.append(f"the table holds {model.n_protocols} protocols; only the one with most "
                        f"points ({len(model.rows)}) is used")
    for m in messages:
        warnings.warn(m, CalibrationWarning, stacklevel=2)
    used = model.rows[0]
    return CalibrationResult(parameters, predicted, target, tol, misfit, matched, nearest,
                             messages, ranges, relation,
                             {"pressures_pa": used.get("pressures_pa"),
                              "protocol": used.get("protocol"), "n_points": len(model.rows)},
                             "multilinear interpolation over the (mu_s, mu_r, sigma_a) grid; "
                             "weighted least squares on a dense lattice, polished by bounded "
                             "Powell; tie-break: nearest to the best measured point")
