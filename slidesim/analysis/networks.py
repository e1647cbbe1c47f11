"""Contact populations, strong/weak networks, floating particles and the load-bearing skeleton
(thesis 4.3.2–4.3.4: 4.5–4.9, 4.10–4.11, 4.19–4.23)."""

from __future__ import annotations

import numpy as np

from slidesim.analysis.fabric import fabric_anisotropy
from slidesim.analysis.stress import ContactGeometry, contact_geometry, principal, stress_tensor
from slidesim.state import DISK_DISK

POPULATIONS = ("s-nr", "ns-r", "s-r", "ns-nr")
MOBILISED = 1.0 - 1e-6


def coordination_number(sim, walls: bool = True, compressive: bool = False) -> float:
    """The one coordination number of slidesim: Z = (2 N_dd + N_dl) / n, a disk–disk contact
    counted at both disks and a wall contact once for its disk (``walls=False``: not at all).

    The contacts counted are the force-bearing ones: any nonzero impulse (a bonded contact in
    traction included), or with ``compressive`` only those pressed together, N > 0 (the
    load-bearing contacts of a relaxation report, :mod:`slidesim.scene.relax`)."""
    c = sim.contacts
    if sim.disks.n == 0 or c.n == 0:
        return 0.0
    counted = c.impulse[:, 0] > 0 if compressive else np.any(c.impulse != 0.0, axis=1)
    dd = c.kind == DISK_DISK
    n_dd = np.count_nonzero(counted & dd)
    n_dl = np.count_nonzero(counted & ~dd) if walls else 0
    return float((2 * n_dd + n_dl) / sim.disks.n)


def populations(geometry: ContactGeometry) -> dict[str, np.ndarray]:
    """Masks of the four populations (4.3.2): sliding when |T| ≥ (1 − 1e-6) μ_s (N + N_a),
    rolling when |S| ≥ (1 − 1e-6) μ_r ℓ (N + N_a); s-nr, ns-r, s-r, ns-nr."""
    g = geometry
    bound = np.maximum(g.bound_n, 0.0)
    sliding = np.abs(g.ft) >= MOBILISED * g.mu_s * bound
    rolling = np.abs(g.moment) >= MOBILISED * g.mu_r * g.roll_length * bound
    return {"s-nr": sliding & ~rolling, "ns-r": ~sliding & rolling, "s-r": sliding & rolling,
            "ns-nr": ~sliding & ~rolling}


def partial_friction(geometry: ContactGeometry, area: float, sign: float = 1.0,
                     masks: dict[str, np.ndarray] | None = None) -> dict[str, float]:
    """μ*(A) = τ(A)/σ for each population A (4.5–4.7), τ(A) = (σ_xy(A) + σ_yx(A))/2 and
    σ = (σ_xx + σ_yy)/2 over all the contacts; they sum to μ*_c (4.8). ``sign`` orients τ
    (−1 for a top wall moving +x with compression-positive stresses)."""
    sigma = stress_tensor(geometry, area)
    mean = 0.5 * (sigma[0, 0] + sigma[1, 1])
    masks = masks if masks is not None else populations(geometry)
    out = {}
    for name, mask in masks.items():
        s = stress_tensor(geometry, area, mask)
        out[name] = float(sign * 0.5 * (s[0, 1] + s[1, 0]) / mean) if mean else float("nan")
    return out


def k_index(partial: dict[str, float]) -> float:
    """k = (μ*_s-nr − μ*_ns-r)/(μ*_s-nr + μ*_ns-r) (4.9); > 0: sliding dominates."""
    a, b = partial["s-nr"], partial["ns-r"]
    return float((a - b) / (a + b)) if (a + b) != 0 else float("nan")


def strong_weak(geometry: ContactGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the strong (f_n > ⟨f_n⟩) and weak (f_n ≤ ⟨f_n⟩) networks."""
    if geometry.n == 0:
        return np.zeros(0, bool), np.zeros(0, bool)
    strong = geometry.fn > geometry.fn.mean()
    return strong, ~strong


def load_bearing_skeleton(sim, geometry: ContactGeometry | None = None) -> np.ndarray:
    """(n,) bool, the disks of the load-bearing skeleton: those left after removing, again
    and again, the floating particles — disks with 0 or 1 force-bearing contacts (a wall
    contact counts) — which also strips the dead branches (thesis fig. 4.11)."""
    g = geometry if geometry is not None else contact_geometry(sim)
    n = sim.disks.n
    carrying = g.fn > 0
    i, j, dd = g.i[carrying], g.j[carrying], g.kind[carrying] == DISK_DISK
    alive = np.ones(n, bool)
    while True:
        live_dd = dd & alive[i] & alive[np.where(dd, j, 0)]
        live_wall = ~dd & alive[i]
        degree = (np.bincount(i[live_dd], minlength=n) + np.bincount(j[live_dd], minlength=n)
                  + np.bincount(i[live_wall], minlength=n))
        drop = alive & (degree < 2)
        if not drop.any():
            return alive
        alive &= ~drop


def force_classes(geometry: ContactGeometry, area: float, theta_sigma: float,
                  sign: float = 1.0, width: float = 0.2, xi_max: float = 4.0) -> dict:
    """a'(ξ) and μ*(ξ) over classes ξ = f_n/⟨f_n⟩ ∈ [ξ − Δξ, ξ + Δξ) (4.19–4.23) of the
    disk–disk contacts, and ξ₀, the first ξ where a'(ξ) turns positive (0 if never negative)."""
    g = geometry.subset(geometry.kind == DISK_DISK)
    if g.n == 0:
        return {"xi": [], "a_signed": [], "mu": [], "xi0": float("nan")}
    xi = g.fn / g.fn.mean()
    sigma = stress_tensor(geometry, area)
    mean = 0.5 * (sigma[0, 0] + sigma[1, 1])
    edges = np.arange(0.0, xi_max + 2 * width, 2 * width)
    centres, a_signed, mu = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (xi >= lo) & (xi < hi) if hi < edges[-1] else (xi >= lo)
        if m.sum() < 5:
            continue
        centres.append(0.5 * (lo + hi))
        a_signed.append(fabric_anisotropy(g.normal[m], theta_sigma)["a_signed"])
        s = stress_tensor(g, area, m)
        mu.append(float(sign * 0.5 * (s[0, 1] + s[1, 0]) / mean))
    xi0 = 0.0
    a_arr = np.array(a_signed)
    neg = np.flatnonzero(a_arr < 0)
    if len(neg) and neg[0] == 0:
        pos = np.flatnonzero(a_arr > 0)
        if len(pos):
            k = pos[0]
            x0, x1, y0, y1 = centres[k - 1], centres[k], a_arr[k - 1], a_arr[k]
            xi0 = float(x0 - y0 * (x1 - x0) / (y1 - y0))
        else:
            xi0 = float("nan")
    return {"xi": centres, "a_signed": a_signed, "mu": mu, "xi0": xi0}


__all__ = ["POPULATIONS", "coordination_number", "populations", "partial_friction", "k_index",
           "strong_weak", "load_bearing_skeleton", "force_classes", "principal"]
