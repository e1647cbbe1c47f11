"""Calibration tables: sweeps of biaxial series on Dask and the inverse look-up (SPEC §5).

A **calibration table** maps contact parameters (μ_s, μ_r, σ_a) to the macroscopic strength of
the simulated material (φ*_P, φ*_R, c, ψ, A*), each point one biaxial series
(:func:`slidesim.labtests.biaxial.run_series`) at the pressures and protocol of a sweep spec.
Its inverse (:func:`calibrate`) answers "which contact parameters give a material with the φ*
and c of my rock?".

- :class:`SweepSpec` — the YAML sweep spec (pydantic, unknown keys are errors).
- :func:`run_sweep` — one task per grid point on a Dask cluster (a ``LocalCluster`` by default,
  a scheduler address for a real cluster, or dask's synchronous scheduler in-process;
  :mod:`slidesim.cluster`); the table
  file is rewritten atomically (temp file + ``os.replace``) after every finished point, and a
  rerun skips the points already stored (keyed by the parameters, pressures and protocol,
  seeds included: every point is deterministic).
- :func:`calibrate` — the inverse look-up, in :mod:`slidesim.calibration_table` (the table as
  data, no simulation) and re-exported here.

The table is a JSON file (format ``slidesim-calibration-table``, version 1), documented in
docs/calibration.md.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import (BaseModel, ConfigDict, Field, ValidationError, ValidationInfo,
                      field_validator, model_validator)

from slidesim.cluster import failure_text, run_tasks
from slidesim.calibration_table import (  # noqa: F401 — the table's API, re-exported
    COHESION_ABS_TOLERANCE, COHESION_REL_TOLERANCE, DEFAULT_TABLE, PARAMETERS,
    PHI_TOLERANCE_DEG, QUANTITIES, TABLE_FORMAT, TABLE_VERSION, THESIS_BETA, UNITS,
    CalibrationResult, CalibrationWarning, SpecError, calibrate, empty_table, load_table,
    write_table_atomic)
from slidesim.labtests.protocols import PROTOCOLS, matching_protocol
from slidesim.strict_types import Integer, Number


# ------------------------------------------------------------------------------- sweep spec
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


_REDUCED = PROTOCOLS["reduced"]


class Protocol(_Strict):
    """The biaxial protocol of every point. The defaults are the named protocol ``reduced``
    (docs/labtests.md, "Reduced protocol"); ``protocol: NAME`` or ``protocol: {name: NAME,
    seeds: [...], ...}`` in a spec starts from a protocol of :mod:`slidesim.labtests.protocols`
    (its pressures too, if the spec gives none), the keys given overriding it. The name is not
    stored: :meth:`protocol_name` finds it again from the settings."""

    n_disks: Integer = Field(_REDUCED.n_disks, ge=20, description="disks per sample")
    seeds: list[int] = Field([1], min_length=1, description="one sample and series per seed; "
                             "the point's values are the means over the seeds")
    d_min_m: Number = Field(_REDUCED.d_min_m, gt=0, description="smallest diameter, m")
    d_max_m: Number = Field(_REDUCED.d_max_m, gt=0, description="largest diameter, m")
    aspect: Number = Field(_REDUCED.aspect, gt=0, description="sample height / width")
    dt_s: Number = Field(_REDUCED.dt_s, gt=0,
                         description="time step at p = 1 MN/m, s (scaled by √(1 MN/m / p))")
    tolerance: Number = Field(_REDUCED.tolerance, gt=0, description="Gauss–Seidel tolerance")
    max_sweeps: Integer = Field(_REDUCED.max_sweeps, ge=1,
                                description="Gauss–Seidel sweeps per step at most")
    strain_max: Number = Field(_REDUCED.strain_max, gt=0, le=0.5,
                               description="stop each test at this ε1")
    inertial_target: Number = Field(_REDUCED.inertial_target, gt=0,
                                    description="inertial number of the loading")
    membrane: Literal["envelope", "column"] = Field(
        _REDUCED.membrane, description="lateral membrane: 'envelope' (pressure on the sample's "
        "outer surface, the default) or 'column' (the thesis' column of disks; fails at "
        "μ_s → 0). Tables made before this field (e.g. the bundled "
        "calibration_table_small.json) used 'column'")

    @model_validator(mode="before")
    @classmethod
    def _named(cls, data):
        if isinstance(data, str):
            data = {"name": data}
        if isinstance(data, dict) and "name" in data:
            data = dict(data)
            name = data.pop("name")
            if name not in PROTOCOLS:
                raise ValueError(f"protocol name {name!r}: unknown; use one of "
                                 f"{', '.join(PROTOCOLS)}")
            base = PROTOCOLS[name]
            data = {**{k: getattr(base, k) for k in cls.model_fields if k != "seeds"}, **data}
        return data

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

    def protocol_name(self, pressures) -> str | None:
        """The named protocol these settings and ``pressures`` (N/m) are, else None."""
        return matching_protocol({**self.model_dump(), "pressures_pa": list(pressures)})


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

    @model_validator(mode="before")
    @classmethod
    def _named_pressures(cls, data):
        """A named protocol brings its pressures when the spec gives none."""
        if isinstance(data, dict) and "pressures_pa" not in data:
            proto = data.get("protocol")
            name = proto if isinstance(proto, str) else (
                proto.get("name") if isinstance(proto, dict) else None)
            if isinstance(name, str) and name in PROTOCOLS:
                data = {**data, "pressures_pa": list(PROTOCOLS[name].pressures_pa)}
        return data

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
           "pressures_pa": [float(p) for p in pressures], "protocol": protocol.model_dump(),
           "protocol_name": protocol.protocol_name(pressures)}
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
        row.update(failed=failure_text(exc), wall_time_s=time.perf_counter() - start)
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
    (``distributed.Client(address)``); :func:`slidesim.cluster.run_tasks` runs them.
    ``progress(row, done, total)`` is called as points finish. The table is written after every point, so an interrupted sweep loses at most the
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

    tasks = [(f"calibration-point-{point_key(p, spec.pressures_pa, spec.protocol)}",
              (p, spec.pressures_pa, spec.protocol)) for p in todo]
    label = run_tasks(run_point, tasks, lambda key, row: store(row), scheduler=scheduler,
                      n_workers=n_workers, what="sweeps")
    failed = sum("failed" in r for r in rows)
    return SweepReport(str(out), n_points, n_points - len(todo), len(rows), failed,
                       time.perf_counter() - start, label, rows)
