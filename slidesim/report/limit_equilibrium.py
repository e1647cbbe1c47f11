"""Limit-equilibrium estimate of the slab's stability against the water height (SPEC §6 gates:
"agreement with a limit-equilibrium estimate of the same section").

Model (two blocks, forces per metre of slice, (t, n) = downslope bedding direction and upward
normal of the rupture surface SR, dip θ):

- **Active slab** on SR: length L_SR, thickness H (normal to SR), weight W = γ H L_SR with the bulk
  unit weight γ = ρ ν g (grain density × solid fraction × g). Water acts as in the DEM
  (:mod:`slidesim.loads.water_table`, thesis 5.9): a body force ν γ_w cos θ per unit volume
  below the table, normal to the bedding. For a table parallel to SR at height h_w (normal to
  SR) the uplift on the slab is U(h_w) = ν γ_w cos θ L_SR min(h_w, H) (this is the part of the
  thesis' U_SR = ∫ p dl = γ_w cos θ h_w L_SR that the DEM's disks carry, U = ν ∫ p dl).
  Then N'_SR = W cos θ − U, the driving force is D = W sin θ and SR resists
  R_SR = c_SR L_SR + N'_SR tan φ_SR.
- **Toe** at the lower end of SR: the slab pushes a bedding-parallel thrust P onto the toe, whose
  capacity P_toe is the smaller of
  (a) *sliding up the buttress BF*: the passive wedge between the plane normal to SR through the
      toe, BF (at angle β to t) and the slab top (area H² cot β / 2, with its own weight and
      uplift) slides up BF, resisting c_BF L_BF + N_BF tan φ_BF with L_BF = H / sin β the
      sheared length of BF. Equilibrium of the wedge along and across BF gives
      P_a (cos β − tan φ_BF sin β) = c_BF L_BF + tan φ_BF (W_p cos(β − θ) − U_p cos β)
                                     − W_p sin(θ − β) − U_p sin β;
      when cos β ≤ tan φ_BF sin β (β ≥ 90° − φ_BF) the thrust lies inside BF's friction cone:
      the wedge is self-locking, P_a = ∞ (the bundled section: β = 61.6°, φ_BF = 35°);
  (b) *compressive failure of the toe material* (thesis 5.3.5: "la force N_FB est égale à la
      résistance en compression du monoclinal"), a Rankine passive estimate along the bedding:
      P_b = ∫₀^H (K_p σ'_n + 2 c_m √K_p) dz = K_p cos θ (γ H² − ν γ_w min(h_w, H)²)/2
      + 2 c_m √K_p H, K_p = tan²(45° + φ_m/2), only when a material strength is given.
- **Factor of safety** FS = (R_SR + P_toe) / D: the available resistance along the bedding over the
  driving force (not a strength-reduction factor; FS = 1 is the same limit state). Without a
  buttress and with c = 0 it is the dry infinite slope tan φ / tan θ.

Strengths of a line from its contact parameters (5.1–5.4): φ* = atan μ_s, c = σ_a tan φ*.

Scope: a planar SR and a straight table parallel to it, measured from SR. A section or a table
outside it (a polyline SR, a polyline or otherwise dipping table) raises :class:`NotApplicable`
rather than giving a number for another geometry (:func:`check_applicable`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.optimize import brentq

from slidesim.errors import InputError
from slidesim.loads.base import GRAVITY_M_S2 as G

GAMMA_W = 9810.0
SOLID_FRACTION = 0.84
"""Default solid fraction ν of a relaxed polydisperse packing (SPEC §6)."""
PARALLEL_TOLERANCE_DEG = 0.5
"""Largest angle (degrees) between a segment of SR, or the table, and SR's chord that still
counts as planar and parallel."""


class NotApplicable(InputError):
    """The section or the water table is outside the model's geometry (planar SR, table
    parallel to it): the estimate would be for another slope, so none is given."""


def check_applicable(case, section, rupture: str) -> None:
    """Raise :class:`NotApplicable`, naming what differs and the way out, unless SR
    (``rupture``, a line of the case's cross-section ``section``) is planar and the case's
    water table (if any) is straight, parallel to SR and measured from it."""
    from slidesim.loads.water_table import PlaneTable

    sr = np.asarray(section.line(rupture).points, float)
    chord = PlaneTable.parallel_to(sr).dip_deg
    for k, (a, b) in enumerate(zip(sr[:-1], sr[1:])):
        dip = PlaneTable.parallel_to(np.array([a, b])).dip_deg
        if abs(dip - chord) > PARALLEL_TOLERANCE_DEG:
            raise NotApplicable(
                f"{rupture} is a polyline (segment {k} dips {dip:.1f}°, the line {chord:.1f}°): "
                "the estimate assumes a planar rupture surface; compare with the DEM's own "
                "critical height only")
    wt = case.triggers.water_table
    if wt is None:
        return
    if wt.form == "polyline":
        raise NotApplicable("the water table is a polyline: the estimate assumes a table "
                            f"parallel to {rupture}; use dip_deg or leave the table parallel")
    reference = wt.reference_line(case.line_roles)
    if reference != rupture:
        raise NotApplicable(f"the water table is measured from line {reference!r}: the "
                            f"estimate assumes a table parallel to {rupture} and measured from it")
    if wt.form == "dip" and abs(wt.dip_deg - chord) > PARALLEL_TOLERANCE_DEG:
        raise NotApplicable(f"the water table dips {wt.dip_deg:g}°, {rupture} {chord:.1f}°: the "
                            f"estimate assumes a table parallel to {rupture}")


@dataclass(frozen=True)
class Strength:
    """Mohr–Coulomb strength: friction angle φ (degrees) and cohesion c (N/m² = N/m on the slice)."""

    phi_deg: float
    cohesion: float = 0.0

    @classmethod
    def from_contacts(cls, mu_s: float, sigma_a: float) -> "Strength":
        """A line's strength from its contact parameters: φ* = atan μ_s, c = σ_a tan φ* (5.1–5.4)."""
        return cls(math.degrees(math.atan(mu_s)), sigma_a * mu_s)

    @property
    def tan_phi(self) -> float:
        return math.tan(math.radians(self.phi_deg))


@dataclass(frozen=True)
class SlabGeometry:
    """The slab on the rupture surface.

    dip_deg: θ of SR; length: L_SR (m); thickness: H normal to SR (m); buttress_deg: angle β
    between the downslope bedding direction and BF (degrees, None: no buttress); density:
    grain density ρ (kg/m³); solid_fraction ν; gamma_w (N/m³).
    """

    dip_deg: float
    length: float
    thickness: float
    buttress_deg: float | None = None
    density: float = 2600.0
    solid_fraction: float = SOLID_FRACTION
    gamma_w: float = GAMMA_W

    def __post_init__(self):
        if not (0 < self.dip_deg < 90 and self.length > 0 and self.thickness > 0):
            raise InputError("slab geometry: need 0 < dip < 90°, length > 0 m, thickness > 0 m")
        if self.buttress_deg is not None and not 0 < self.buttress_deg < 180:
            raise InputError("slab geometry: buttress angle must be in (0°, 180°)")

    @property
    def unit_weight(self) -> float:
        """γ = ρ ν g, N/m³."""
        return self.density * self.solid_fraction * G

    @classmethod
    def from_case(cls, case, section, solid_fraction: float = SOLID_FRACTION,
                  rupture: str | None = None, buttress: str | None = None) -> "SlabGeometry":
        """Read SR (role rupture_surface), BF (role buttress), the domains' total thickness
        normal to SR and their area-weighted density from a validated Case and its
        cross-section ``section`` (m); raises :class:`NotApplicable` outside the model's
        geometry (:func:`check_applicable`)."""
        roles = case.line_roles
        rupture = rupture or next((n for n, r in roles.items() if r == "rupture_surface"), None)
        if rupture is None:
            raise InputError("limit equilibrium: the case has no line with role rupture_surface")
        if buttress is None:
            buttress = next((n for n, r in roles.items() if r == "buttress"), None)
        check_applicable(case, section, rupture)
        sr = np.asarray(section.line(rupture).points, float)
        a, b = sr[0], sr[-1]
        if b[1] > a[1]:
            a, b = b, a  # a: upper end, b: lower end (the toe)
        t = (b - a) / np.linalg.norm(b - a)
        n = np.array([-t[1], t[0]])
        if n[1] < 0:
            n = -n
        dip = math.degrees(math.atan2(-t[1], abs(t[0])))
        areas, densities, heights = [], [], []
        for dom in section.domains:
            coords = shapely.get_coordinates(dom.polygon)
            heights.append(float(np.max((coords - a) @ n)))
            areas.append(float(dom.polygon.area))
            densities.append(case.materials[dom.material].density_kg_m3)
        if not areas:
            raise InputError("limit equilibrium: the section has no domains")
        density = float(np.average(densities, weights=areas))
        beta = None
        if buttress is not None:
            bf = np.asarray(section.line(buttress).points, float)
            ends = (bf[0], bf[1]) if np.linalg.norm(bf[0] - b) <= np.linalg.norm(bf[-1] - b) \
                else (bf[-1], bf[-2])
            d = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
            beta = math.degrees(math.atan2(float(d @ n), float(d @ t)))
        wt = case.triggers.water_table
        gamma_w = GAMMA_W if wt is None else wt.gamma_w_n_m3
        return cls(dip, float(np.linalg.norm(sr[-1] - sr[0])), max(heights), beta, density,
                   solid_fraction, gamma_w)


TABLE_5_1_MATERIAL = Strength(38.5, 88e3)
"""Peak strength of the thesis' granular material (table 5.1: φ*_P 38.5°, c_P 88 kN/m)."""


@dataclass(frozen=True)
class Strengths:
    """Strengths of SR, of BF (None: no buttress) and of the slab material (None: no
    compressive toe failure)."""

    rupture: Strength
    buttress: Strength | None = None
    material: Strength | None = None
    toe_capacity_n: float | None = None
    """N/m: a given toe capacity (e.g. the buttress thrust a DEM run reached before failure)
    in place of the two toe mechanisms."""

    @classmethod
    def from_case(cls, case, material: Strength | None | str = "auto") -> "Strengths":
        """Strengths of SR and BF at the start of the run from the case's lines through
        (5.1–5.4): the peak strength of a line the preparation cements, the residual one
        (friction only) of a line it leaves uncemented (``run.preparation.relaxation.
        cement_lines_at_rest`` of the creep method); ``material``: the slab's peak strength,
        or "auto": table 5.1 when every material has the table 5.1 contact parameters
        (μ_s 0.3, μ_r 0.1, σ_a 100 kN/m), else None."""
        lines = case.resolved_lines()
        roles = case.line_roles
        sr = next((n for n, r in roles.items() if r == "rupture_surface"), None)
        bf = next((n for n, r in roles.items() if r == "buttress"), None)
        if sr is None:
            raise InputError("limit equilibrium: the case has no line with role rupture_surface")

        relaxation = case.run.preparation.relaxation
        cemented = (None if relaxation.method != "creep"
                    else getattr(relaxation, "cement_lines_at_rest", None))

        def strength(name):
            line = lines[name]
            if cemented is not None and name not in cemented:
                line = line["residual"]
            return Strength.from_contacts(line["mu_s"], line["sigma_a_n_m"])

        if material == "auto":
            thesis = all(math.isclose(m.mu_s, 0.3) and math.isclose(m.mu_r, 0.1)
                         and math.isclose(m.sigma_a_n_m, 1e5) for m in case.materials.values())
            material = TABLE_5_1_MATERIAL if thesis else None
        return cls(strength(sr), None if bf is None else strength(bf), material)


@dataclass
class SafetyResult:
    """Terms of the factor of safety at one water height (forces in N per metre of slice)."""

    water_height: float
    factor_of_safety: float
    driving: float
    uplift: float
    normal_effective_sr: float
    resisting_sr: float
    toe_capacity: float
    toe_mechanism: str

    def __float__(self) -> float:
        return self.factor_of_safety

    def __str__(self) -> str:
        toe = "∞" if math.isinf(self.toe_capacity) else f"{self.toe_capacity / 1e6:.4g} MN"
        return (f"h_w = {self.water_height:.3g} m: FS = {self.factor_of_safety:.4f} "
                f"(driving {self.driving / 1e6:.4g} MN, SR {self.resisting_sr / 1e6:.4g} MN with "
                f"N'_SR {self.normal_effective_sr / 1e6:.4g} MN, U {self.uplift / 1e6:.4g} MN, "
                f"toe {toe} [{self.toe_mechanism}])")


def _uplift_area(h_w: float, width: float, thickness: float) -> float:
    return width * min(max(h_w, 0.0), thickness)


def factor_of_safety(h_w: float, geometry: SlabGeometry, strengths: Strengths) -> SafetyResult:
    """FS of the slab for a table parallel to SR at height h_w (m, normal to SR)."""
    g = geometry
    theta = math.radians(g.dip_deg)
    gamma = g.unit_weight
    buoy = g.solid_fraction * g.gamma_w * math.cos(theta)  # N/m³ of slab, normal to SR
    H, L = g.thickness, g.length
    weight = gamma * H * L
    uplift = buoy * _uplift_area(h_w, L, H)
    normal = weight * math.cos(theta) - uplift
    sr = strengths.rupture
    resisting = sr.cohesion * L + max(normal, 0.0) * sr.tan_phi
    driving = weight * math.sin(theta)
    hw = min(max(h_w, 0.0), H)

    capacities = {}
    if strengths.toe_capacity_n is not None:
        capacities["given"] = float(strengths.toe_capacity_n)
    elif g.buttress_deg is not None and strengths.buttress is not None:
        beta = math.radians(g.buttress_deg)
        bf = strengths.buttress
        wedge_w = gamma * 0.5 * H * H / math.tan(beta)
        wedge_u = buoy * 0.5 * hw * hw / math.tan(beta)
        denominator = math.cos(beta) - bf.tan_phi * math.sin(beta)
        if denominator <= 0:
            capacities["BF sliding (self-locking)"] = math.inf
        else:
            numerator = (bf.cohesion * H / math.sin(beta)
                         + bf.tan_phi * (wedge_w * math.cos(beta - theta) - wedge_u * math.cos(beta))
                         - wedge_w * math.sin(theta - beta) - wedge_u * math.sin(beta))
            capacities["BF sliding"] = max(numerator / denominator, 0.0)
    if strengths.material is not None and g.buttress_deg is not None \
            and strengths.toe_capacity_n is None:
        m = strengths.material
        kp = math.tan(math.radians(45.0 + 0.5 * m.phi_deg)) ** 2
        capacities["toe compression"] = (kp * math.cos(theta) * 0.5 * (gamma * H * H - buoy * hw * hw)
                                         + 2.0 * m.cohesion * math.sqrt(kp) * H)
    if capacities:
        mechanism = min(capacities, key=capacities.get)
        toe = capacities[mechanism]
    else:
        mechanism, toe = "none", 0.0
    fs = (resisting + toe) / driving
    return SafetyResult(float(h_w), fs, driving, uplift, normal, resisting, toe, mechanism)


@dataclass
class CriticalHeight:
    """Water height where FS = 1 (None: FS stays on one side of 1 over [0, h_max])."""

    height: float | None
    fs_dry: float
    fs_max_height: float
    h_max: float

    def __str__(self) -> str:
        if self.height is None:
            state = "stable" if self.fs_max_height > 1 else "unstable when dry"
            return (f"no critical water height in [0, {self.h_max:g}] m ({state}: FS dry "
                    f"{self.fs_dry:.4f}, FS at {self.h_max:g} m {self.fs_max_height:.4f})")
        return (f"critical water height {self.height:.4g} m (FS dry {self.fs_dry:.4f}, "
                f"FS at {self.h_max:g} m {self.fs_max_height:.4f})")


def critical_water_height(geometry: SlabGeometry, strengths: Strengths,
                          h_max: float | None = None, xtol: float = 1e-6) -> CriticalHeight:
    """Root of FS(h_w) = 1 on [0, h_max] (default h_max = the slab thickness), by brentq."""
    h_max = geometry.thickness if h_max is None else float(h_max)
    f0 = factor_of_safety(0.0, geometry, strengths).factor_of_safety
    f1 = factor_of_safety(h_max, geometry, strengths).factor_of_safety
    if (f0 - 1.0) * (f1 - 1.0) > 0:
        return CriticalHeight(None, f0, f1, h_max)
    root = brentq(lambda h: factor_of_safety(h, geometry, strengths).factor_of_safety - 1.0,
                  0.0, h_max, xtol=xtol)
    return CriticalHeight(float(root), f0, f1, h_max)
