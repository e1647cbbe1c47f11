"""The sweep spec of a calibration table: the grid, the pressures and the biaxial protocol.

:class:`SweepSpec` (YAML, pydantic, unknown keys are errors; docs/calibration.md) and its
:class:`Protocol`, which may start from a named protocol of :mod:`slidesim.labtests.protocols`
(``protocol: peak``). :func:`point_key` and :func:`series_key` are the stable keys under which
a table stores a point and one seed's series of it. The sweep itself: :mod:`slidesim.calibration`.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Literal

from pydantic import (BaseModel, ConfigDict, Field, ValidationError, ValidationInfo,
                      field_validator, model_validator)

from slidesim.calibration_table import PARAMETERS, SpecError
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


# --------------------------------------------------------------------------------- the keys
def point_key(point: dict, pressures, protocol: Protocol) -> str:
    """Stable key of one table point: a hash of its parameters, pressures and protocol (the
    seeds included), so a rerun of the same spec finds it and a changed protocol does not."""
    canon = {"point": {k: float(point[k]) for k in PARAMETERS},
             "pressures_pa": [float(p) for p in pressures],
             "protocol": protocol.model_dump()}
    text = json.dumps(canon, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def series_key(point: dict, pressures, protocol: Protocol, seed: int) -> str:
    """Stable key of one seed's series at a point: the point's key with the seeds replaced by
    this seed alone, so a point whose seeds grow reuses the series it already has."""
    canon = {"point": {k: float(point[k]) for k in PARAMETERS},
             "pressures_pa": [float(p) for p in pressures],
             "protocol": {**protocol.model_dump(), "seeds": None}, "seed": int(seed)}
    text = json.dumps(canon, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]
