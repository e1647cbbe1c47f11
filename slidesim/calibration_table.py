"""Calibration tables as data: the file, and its inverse look-up (SPEC §5).

A **calibration table** maps contact parameters (μ_s, μ_r, σ_a) to the macroscopic strength of
the simulated material (φ*_P, φ*_R, c, ψ, A*); :mod:`slidesim.calibration` builds one with
biaxial series on Dask. This module reads and writes the file (format
``slidesim-calibration-table``, version 1, docs/calibration.md) and inverts it
(:func:`calibrate`: multilinear interpolation over the (μ_s, μ_r, σ_a) grid, a weighted
least-squares inverse, the nearest measured points and extrapolation warnings), with no
simulation: case files use it for their strength targets (:mod:`slidesim.strength_targets`).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

TABLE_FORMAT = "slidesim-calibration-table"
TABLE_VERSION = 1
PARAMETERS = ("mu_s", "mu_r", "sigma_a_pa")
QUANTITIES = ("phi_peak_deg", "phi_res_deg", "cohesion_pa", "dilatancy_deg", "adhesion_pa")
UNITS = {"mu_s": "1", "mu_r": "1", "sigma_a_pa": "N/m", "phi_peak_deg": "deg",
         "phi_res_deg": "deg", "cohesion_pa": "N/m", "cohesion_res_pa": "N/m",
         "dilatancy_deg": "deg", "adhesion_pa": "N/m", "wall_time_s": "s"}
# the bundled default table of `slidesim calibrate` (in a source checkout)
DEFAULT_TABLE = Path(__file__).resolve().parent / "data" / "calibration_table_small.json"
# matching tolerances of the inverse: the accuracy budget of docs/labtests.md (1°, 10 % of c)
PHI_TOLERANCE_DEG = 1.0
COHESION_REL_TOLERANCE = 0.10
COHESION_ABS_TOLERANCE = 5e3  # N/m, floor for targets c ≈ 0
# A* ≈ β σ_a (SPEC §5, 3.15): the thesis' β; the table's own fit is preferred when it has σ_a > 0
THESIS_BETA = 1.4


class SpecError(ValueError):
    """A sweep spec or a table that cannot be used; the message names the field."""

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
    interpolators: dict = field(default_factory=dict, repr=False)  # quantity -> built once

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
        interp = self.interpolators.get(quantity)
        if interp is None:  # built once: the polish calls this thousands of times
            index = tuple(slice(None) if k in free else 0 for k in range(3))
            interp = RegularGridInterpolator([self.axes[k] for k in free],
                                             self.values[quantity][index], method="linear",
                                             bounds_error=False, fill_value=None)
            self.interpolators[quantity] = interp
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
