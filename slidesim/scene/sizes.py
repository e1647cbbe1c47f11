"""Grain size distributions (SPEC §1), reproducible from a ``numpy.random.Generator``.

In 2D a disk's "volume" is its area π d²/4 (× 1 m), so a volume (mass) fraction is an area
fraction. A distribution given by area fraction is sampled by number through the number density
f_N(d) ∝ f_A(d) / d².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class SizeDistributionError(ValueError):
    """Invalid size distribution parameters."""


def _check_range(d_min: float, d_max: float, what: str):
    if not (np.isfinite(d_min) and np.isfinite(d_max)):
        raise SizeDistributionError(f"{what}: d_min and d_max must be finite, got {d_min}, {d_max}")
    if d_min <= 0:
        raise SizeDistributionError(f"{what}: d_min must be > 0 m, got {d_min}")
    if not d_min < d_max:
        raise SizeDistributionError(
            f"{what}: need d_min < d_max, got d_min={d_min}, d_max={d_max} (for one size use "
            f"a tiny spread, e.g. UniformByNumber(d, d*1.0001))")


class _Distribution:
    """Shared helpers: ``sample_area`` and per-distribution ``d_min`` / ``d_max``."""

    d_min: float
    d_max: float

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def mean_diameter_by_number(self) -> float:  # pragma: no cover
        raise NotImplementedError

    def mean_area_by_number(self) -> float:  # pragma: no cover
        raise NotImplementedError

    def sample_area(self, total_area: float, rng: np.random.Generator) -> np.ndarray:
        """Diameters (m) drawn in order until their disk areas π d²/4 sum to ``total_area`` (m²);
        the disk that reaches the target is included."""
        if not total_area > 0:
            raise SizeDistributionError(f"total_area must be > 0 m², got {total_area}")
        chunks, area = [], 0.0
        batch = max(16, int(1.1 * total_area / self.mean_area_by_number()) + 16)
        while True:
            d = self.sample(batch, rng)
            cum = area + np.cumsum(0.25 * math.pi * d * d)
            k = int(np.searchsorted(cum, total_area))  # first index with cum >= total_area
            if k < len(d):
                chunks.append(d[: k + 1])
                return np.concatenate(chunks)
            chunks.append(d)
            area = float(cum[-1])
            batch = max(16, batch // 4)


@dataclass(frozen=True)
class UniformByVolume(_Distribution):
    """Cumulative area (volume) fraction linear in d on [d_min, d_max] (SPEC §1).

    Number density ∝ d⁻²: F_N(d) = (1/d_min − 1/d) / (1/d_min − 1/d_max), sampled by inverse CDF.
    """

    d_min: float
    d_max: float

    def __post_init__(self):
        _check_range(self.d_min, self.d_max, "UniformByVolume")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        u = rng.random(int(n))
        a, b = 1.0 / self.d_min, 1.0 / self.d_max
        return 1.0 / (a - u * (a - b))

    def cdf_by_area(self, d) -> np.ndarray:
        d = np.clip(np.asarray(d, dtype=float), self.d_min, self.d_max)
        return (d - self.d_min) / (self.d_max - self.d_min)

    def mean_diameter_by_number(self) -> float:
        a, b = 1.0 / self.d_min, 1.0 / self.d_max
        return math.log(self.d_max / self.d_min) / (a - b)

    def mean_area_by_number(self) -> float:
        # <d²> = (d_max − d_min) / (1/d_min − 1/d_max) = d_min d_max
        return 0.25 * math.pi * self.d_min * self.d_max


@dataclass(frozen=True)
class UniformByNumber(_Distribution):
    """Diameters uniform by number on [d_min, d_max]."""

    d_min: float
    d_max: float

    def __post_init__(self):
        _check_range(self.d_min, self.d_max, "UniformByNumber")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.d_min + (self.d_max - self.d_min) * rng.random(int(n))

    def mean_diameter_by_number(self) -> float:
        return 0.5 * (self.d_min + self.d_max)

    def mean_area_by_number(self) -> float:
        a, b = self.d_min, self.d_max
        return 0.25 * math.pi * (a * a + a * b + b * b) / 3.0


class SieveCurve(_Distribution):
    """A sieve curve: cumulative area (mass) fraction passing, piecewise linear in d.

    ``diameters``: (k,) m, strictly increasing, > 0; ``passing_fraction``: (k,), non-decreasing
    from 0 to 1. Between two sieves the area density is constant, so the number density is
    ∝ d⁻² there: a bin [d_k, d_k+1] holding area fraction w_k holds a number fraction
    ∝ w_k (1/d_k − 1/d_k+1) / (d_k+1 − d_k) · 4/π; inside a bin sampling is UniformByVolume.
    """

    def __init__(self, diameters, passing_fraction):
        d = np.asarray(diameters, dtype=float)
        p = np.asarray(passing_fraction, dtype=float)
        if d.ndim != 1 or p.shape != d.shape or len(d) < 2:
            raise SizeDistributionError(
                "SieveCurve: diameters and passing_fraction must be 1-D of the same length >= 2")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(p))):
            raise SizeDistributionError("SieveCurve: the table has non-finite values")
        if d[0] <= 0:
            raise SizeDistributionError(f"SieveCurve: diameters must be > 0 m, got {d[0]}")
        if np.any(np.diff(d) <= 0):
            raise SizeDistributionError("SieveCurve: diameters must be strictly increasing")
        if np.any(np.diff(p) < 0):
            raise SizeDistributionError("SieveCurve: passing_fraction must be non-decreasing (monotone)")
        if abs(p[0]) > 1e-9 or abs(p[-1] - 1.0) > 1e-9:
            raise SizeDistributionError(
                f"SieveCurve: passing_fraction must go from 0 to 1 (fractions, not %), got "
                f"{p[0]} … {p[-1]}")
        self.diameters, self.passing_fraction = d, p
        w = np.diff(p)  # area fraction per bin
        self._area_weight = w
        self._number_weight = w * (1.0 / d[:-1] - 1.0 / d[1:]) / np.diff(d)
        self._number_weight /= self._number_weight.sum()
        used = np.nonzero(w > 0)[0]
        self.d_min, self.d_max = float(d[used[0]]), float(d[used[-1] + 1])

    def __repr__(self):
        return f"SieveCurve(diameters={self.diameters.tolist()}, passing_fraction={self.passing_fraction.tolist()})"

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        n = int(n)
        cum = np.cumsum(self._number_weight)
        k = np.minimum(np.searchsorted(cum, rng.random(n) * cum[-1], side="right"), len(cum) - 1)
        lo, hi = self.diameters[k], self.diameters[k + 1]
        u = rng.random(n)
        a, b = 1.0 / lo, 1.0 / hi
        return 1.0 / (a - u * (a - b))

    def cdf_by_area(self, d) -> np.ndarray:
        return np.interp(d, self.diameters, self.passing_fraction)

    def mean_diameter_by_number(self) -> float:
        d = self.diameters
        a, b = 1.0 / d[:-1], 1.0 / d[1:]
        with np.errstate(invalid="ignore", divide="ignore"):
            bin_mean = np.where(a > b, np.log(d[1:] / d[:-1]) / (a - b), d[:-1])
        return float(np.sum(self._number_weight * bin_mean))

    def mean_area_by_number(self) -> float:
        d = self.diameters
        return float(0.25 * math.pi * np.sum(self._number_weight * d[:-1] * d[1:]))


def size_distributions(case) -> dict:
    """Domain name → size distribution of its material (``materials.*.grains``)."""
    out = {}
    for domain, material in case.domain_materials.items():
        g = case.materials[material].grains
        if g.law == "uniform_volume":
            out[domain] = UniformByVolume(g.d_min_m, g.d_max_m)
        elif g.law == "uniform_number":
            out[domain] = UniformByNumber(g.d_min_m, g.d_max_m)
        else:
            out[domain] = SieveCurve([row[0] for row in g.sieve], [row[1] for row in g.sieve])
    return out
