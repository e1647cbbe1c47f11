"""Strength targets of a case file mapped to contact parameters.

A geotechnical engineer knows a rock's friction angle and cohesion, not μ_s, μ_r and σ_a.
A case file may give, instead of the contact parameters,

- for a material, ``strength: {phi_peak_deg, c_peak_kpa[, phi_res_deg]}``: looked up in a
  calibration table (:func:`slidesim.calibration_table.calibrate`, the bundled table by default,
  ``calibration_table`` to name another) — the (μ_s, μ_r, σ_a) whose biaxial tests gave that
  peak friction angle and cohesion;
- for a line, ``strength: {phi_deg, c_kpa}``: mapped by the thesis' line relations
  (eqs. 5.1–5.4: the line's friction angle is that of its contacts, φ* ≈ φ_s, and its cohesion
  c ≈ σ_a tan φ*), so μ_s = tan φ and σ_a = c / tan φ.

Units: in 2D a cohesion is a force per metre of section per metre of depth; ``c_peak_kpa`` in
kPa is that force in kN per metre of depth (the tables' c in kN/m).

A target the table cannot reach within its tolerance (1° on φ*, 10 % on c) is refused, with
the nearest values the table reaches and the parameters that give them. The mapping carries
the table's own error: its protocol's (docs/calibration.md), not only the look-up's misfit.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path


class StrengthTargetError(ValueError):
    """A strength target that no contact parameters of the table reach; the message names the
    nearest reachable values and what to do."""


@dataclass(frozen=True)
class MaterialMapping:
    """The contact parameters chosen for a material's strength target, and what the table
    predicts there.

    mu_s, mu_r (dimensionless), sigma_a_n_m (N/m); predicted: φ*_P (°), c (N/m) [, φ*_R (°)]
    at those parameters; misfit: √Σ((predicted − target)/tolerance)² (≤ 1: within 1° / 10 %);
    table: the file; protocol: its biaxial protocol (disks, seeds, tolerance, pressures).
    """

    mu_s: float
    mu_r: float
    sigma_a_n_m: float
    predicted: dict
    misfit: float
    table: str
    protocol: dict

    def summary(self) -> str:
        """One line for ``slidesim check``."""
        pred = self.predicted
        text = (f"μ_s {self.mu_s:.4g}, μ_r {self.mu_r:.4g}, σ_a {self.sigma_a_n_m / 1e3:.4g} kN/m; "
                f"the table predicts φ*_P {pred['phi_peak_deg']:.1f}°, c "
                f"{pred['cohesion_pa'] / 1e3:.1f} kPa")
        if "phi_res_deg" in pred:
            text += f", φ*_R {pred['phi_res_deg']:.1f}°"
        proto = self.protocol.get("protocol") or {}
        if proto:
            text += (f" (misfit {self.misfit:.2f}; table {Path(self.table).name}: "
                     f"{proto.get('n_disks')} disks, seeds {proto.get('seeds')}, tolerance "
                     f"{proto.get('tolerance')}; its error: docs/calibration.md)")
        return text


@lru_cache(maxsize=8)
def _table(path: str) -> dict:
    from slidesim.calibration_table import load_table

    return load_table(path)


def default_table_path() -> Path:
    from slidesim.calibration_table import DEFAULT_TABLE

    return DEFAULT_TABLE


def material_parameters(phi_peak_deg: float, c_peak_kpa: float, phi_res_deg: float | None = None,
                        table_path: str | Path | None = None) -> MaterialMapping:
    """(μ_s, μ_r, σ_a) of the calibration table whose (φ*_P, c [, φ*_R]) match the target.

    Raises :class:`StrengthTargetError` when the best match misses the target by more than
    the tolerance (1°, 10 % of c or 5 kPa), naming the nearest reachable values. Look-ups are
    cached per process (layers of one rock share one).
    """
    path = Path(table_path) if table_path is not None else default_table_path()
    return _material_parameters(float(phi_peak_deg), float(c_peak_kpa),
                                None if phi_res_deg is None else float(phi_res_deg),
                                str(path.resolve()))


@lru_cache(maxsize=64)
def _material_parameters(phi_peak_deg, c_peak_kpa, phi_res_deg, table_path) -> MaterialMapping:
    from slidesim.calibration_table import CalibrationWarning, SpecError, calibrate

    path = Path(table_path)
    if not path.is_file():
        raise StrengthTargetError(f"no calibration table at {path}; fix: give "
                                  "calibration_table, or contact parameters instead of strength")
    try:
        table = _table(str(path.resolve()))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CalibrationWarning)
            result = calibrate(table, phi_peak_deg, c_peak_kpa * 1e3, phi_res_deg)
    except SpecError as exc:
        raise StrengthTargetError(f"calibration table {path}: {exc}") from None
    pred = {k: float(v) for k, v in result.predicted.items()}
    params = result.parameters
    if not result.matched:
        reach = (f"φ*_P {pred['phi_peak_deg']:.1f}°, c {pred['cohesion_pa'] / 1e3:.1f} kPa"
                 + (f", φ*_R {pred['phi_res_deg']:.1f}°" if "phi_res_deg" in pred else ""))
        ranges = "; ".join(f"{q} {lo:.3g} to {hi:.3g}" for q, (lo, hi) in result.ranges.items()
                           if q in ("phi_peak_deg", "cohesion_pa", "phi_res_deg"))
        raise StrengthTargetError(
            f"the calibration table {path.name} does not reach φ*_P {phi_peak_deg:g}°, c "
            f"{c_peak_kpa:g} kPa within 1° and 10 %: the nearest it reaches is {reach} (μ_s "
            f"{params['mu_s']:.3g}, μ_r {params['mu_r']:.3g}, σ_a {params['sigma_a_pa'] / 1e3:.3g} "
            f"kN/m; the table covers {ranges}, c in N/m); fix: choose a target in that range, "
            "extend the table (slidesim sweep, docs/calibration.md), or give mu_s, mu_r, "
            "sigma_a_n_m directly")
    return MaterialMapping(float(params["mu_s"]), float(params["mu_r"]),
                           float(params["sigma_a_pa"]), pred, float(result.misfit), str(path),
                           dict(result.protocol))


def line_parameters(phi_deg: float, c_kpa: float) -> tuple[float, float]:
    """(μ_s, σ_a in N/m) of a line with friction angle ``phi_deg`` and cohesion ``c_kpa``
    (eqs. 5.1–5.4: φ* ≈ φ_s, c ≈ σ_a tan φ*). A cohesive line needs φ > 0."""
    if not 0.0 <= phi_deg < 90.0:
        raise StrengthTargetError(f"phi_deg must be in [0, 90), got {phi_deg:g}")
    if c_kpa < 0.0:
        raise StrengthTargetError(f"c_kpa must be ≥ 0, got {c_kpa:g}")
    mu_s = math.tan(math.radians(phi_deg))
    if c_kpa > 0.0 and mu_s == 0.0:
        raise StrengthTargetError("a cohesive line needs phi_deg > 0 (c ≈ σ_a tan φ*, eq. 5.3); "
                                  "fix: give phi_deg > 0, or sigma_a_n_m directly")
    sigma_a = c_kpa * 1e3 / mu_s if c_kpa > 0.0 else 0.0
    return mu_s, sigma_a
