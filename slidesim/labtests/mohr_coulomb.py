"""Mohr–Coulomb envelopes from Mohr circles by least squares (thesis 3.2.3, fig. 3.7).

A circle (σ1, σ2) of centre s = (σ1 + σ2)/2 and radius t = (σ1 − σ2)/2 is tangent to the line
τ = c + σ tan φ when t = s sin φ + c cos φ. A straight-line fit t = a + b s over the circles gives
sin φ = b and c = a / cos φ; the standard errors of a and b (scipy.stats.linregress) are
propagated to φ and c, and 95 % confidence intervals use Student's t with n − 2 degrees of
freedom. A* = c / tan φ is the adhesion (the envelope's intercept with the σ axis, 3.16).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats


@dataclass
class Envelope:
    """A fitted envelope: φ (deg) and c (N/m) with standard errors and 95 % half-widths,
    A* = c / tan φ (N/m), the number of circles and the fit's r²."""

    phi_deg: float
    cohesion: float
    phi_stderr_deg: float
    cohesion_stderr: float
    phi_ci95_deg: float
    cohesion_ci95: float
    adhesion: float
    n_circles: int
    r_squared: float

    def as_dict(self) -> dict:
        return asdict(self)


def fit_envelope(sigma1, sigma2) -> Envelope:
    """Least-squares Mohr–Coulomb envelope tangent to the circles (σ1_k, σ2_k), N/m."""
    s1 = np.asarray(sigma1, float)
    s2 = np.asarray(sigma2, float)
    if s1.shape != s2.shape or s1.size < 2:
        raise ValueError("fit_envelope: need ≥ 2 circles (σ1, σ2) of the same length")
    centre, radius = 0.5 * (s1 + s2), 0.5 * (s1 - s2)
    if s1.size == 2:
        b = (radius[1] - radius[0]) / (centre[1] - centre[0])
        a = radius[0] - b * centre[0]
        b_err = a_err = float("nan")
        r2 = 1.0
    else:
        fit = stats.linregress(centre, radius)
        a, b, a_err, b_err, r2 = fit.intercept, fit.slope, fit.intercept_stderr, fit.stderr, fit.rvalue**2
    b = float(np.clip(b, -0.999999, 0.999999))
    phi = math.asin(b)
    cos_phi = math.cos(phi)
    cohesion = a / cos_phi
    phi_err = b_err / cos_phi
    # c = a / sqrt(1 − b²): ∂c/∂a = 1/cos φ, ∂c/∂b = a b / cos³ φ; a and b are correlated in
    # the regression, but with centres far from 0 the intercept error dominates
    c_err = math.hypot(a_err / cos_phi, a * b * b_err / cos_phi**3)
    tq = stats.t.ppf(0.975, s1.size - 2) if s1.size > 2 else float("nan")
    tan_phi = math.tan(phi)
    return Envelope(math.degrees(phi), float(cohesion), math.degrees(phi_err), float(c_err),
                    math.degrees(tq * phi_err), float(tq * c_err),
                    float(cohesion / tan_phi) if tan_phi > 0 else float("nan"), int(s1.size),
                    float(r2))


def envelope_line(envelope: Envelope, sigma) -> np.ndarray:
    """τ = c + σ tan φ at the normal stresses ``sigma`` (N/m), for plotting."""
    return envelope.cohesion + np.asarray(sigma, float) * math.tan(math.radians(envelope.phi_deg))
