"""Geological cross-sections: polygons (granular domains) and named lines (the box).

A cross-section (SPEC §4, thesis 5.2) is drawn along the slide direction in projected metres
(x along the section, y up). Each polygon is a :class:`Domain` that deposition fills with disks;
each :class:`SectionLine` is a rigid polyline of the box (rupture surface, buttress, ...).

Constructors read a plain mapping or WKT; files (GeoJSON, WKT, GeoPackage, DXF) are read by
:mod:`slidesim.scene.section_files`. :func:`validate` rejects a section before any work is done, with a message that names the feature
and says how to fix it.

WKT text file format (``*.wkt``), one feature per line, ``#`` starts a comment::

    domain <name> <material> POLYGON ((x y, x y, ...))
    line   <name> <role>     LINESTRING (x y, x y, ...)

Names, materials and roles are single words (no spaces).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry.polygon import orient

#: Documented line roles (SPEC §1, §6). Other strings are allowed.
LINE_ROLES = ("rupture_surface", "buttress", "separation_surface", "wall")


class SectionError(ValueError):
    """A cross-section that cannot be used; the message names the feature and the fix."""


@dataclass(frozen=True)
class Domain:
    """A granular domain: a polygon (m) filled by deposition, with a material name."""

    name: str
    polygon: shapely.Polygon
    material: str


@dataclass(frozen=True)
class SectionLine:
    """A named rigid polyline of the box. ``points``: (k, 2) m, k >= 2."""

    name: str
    role: str
    points: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "points", np.asarray(self.points, dtype=float).reshape(-1, 2))

    @property
    def segments(self) -> np.ndarray:
        """(k-1, 2, 2) m: the straight segments [start, end] of the polyline."""
        p = self.points
        return np.stack([p[:-1], p[1:]], axis=1)

    @property
    def geometry(self) -> shapely.LineString:
        return shapely.LineString(self.points)


@dataclass
class CrossSection:
    """Domains (polygons) and lines of a section, in projected metres."""

    domains: list[Domain] = field(default_factory=list)
    lines: list[SectionLine] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    """What reading the file changed (Z dropped, parts joined, units converted), for the user."""

    # ------------------------------------------------------------------ look-up
    def domain(self, name: str) -> Domain:
        for d in self.domains:
            if d.name == name:
                return d
        raise KeyError(f"no domain named {name!r}; domains are {[d.name for d in self.domains]}")

    def line(self, name: str) -> SectionLine:
        for ln in self.lines:
            if ln.name == name:
                return ln
        raise KeyError(f"no line named {name!r}; lines are {[ln.name for ln in self.lines]}")

    @property
    def domain_names(self) -> list[str]:
        return [d.name for d in self.domains]

    @property
    def line_names(self) -> list[str]:
        return [ln.name for ln in self.lines]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) m over all domains and lines."""
        xy = self._all_coordinates()
        if len(xy) == 0:
            raise SectionError("the section is empty: give at least one domain or line")
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def _all_coordinates(self) -> np.ndarray:
        parts = [shapely.get_coordinates(d.polygon) for d in self.domains]
        parts += [ln.points for ln in self.lines]
        parts = [p for p in parts if len(p)]
        return np.concatenate(parts) if parts else np.zeros((0, 2))

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_mapping(cls, d: dict) -> "CrossSection":
        """From ``{"domains": [{"name", "material", "polygon": [[x, y], ...]}],
        "lines": [{"name", "role", "points": [[x, y], ...]}]}``."""
        unknown = set(d) - {"domains", "lines"}
        if unknown:
            raise SectionError(f"unknown section keys {sorted(unknown)}; use 'domains' and 'lines'")
        domains = []
        for i, dd in enumerate(_list_of_dicts(d.get("domains", []), "domains")):
            _require_keys(dd, ("name", "material", "polygon"), f"domain #{i}")
            what = f"domain {dd['name']!r}"
            ring = _points(dd["polygon"], f"{what}: 'polygon'", 3)
            holes = [_points(h, f"{what}: hole", 3) for h in dd.get("holes", []) or []]
            domains.append(Domain(str(dd["name"]), shapely.Polygon(ring, holes), str(dd["material"])))
        lines = []
        for i, ld in enumerate(_list_of_dicts(d.get("lines", []), "lines")):
            _require_keys(ld, ("name", "role", "points"), f"line #{i}")
            pts = _points(ld["points"], f"line {ld['name']!r}: 'points'", 1)  # validate() counts
            lines.append(SectionLine(str(ld["name"]), str(ld["role"]), pts))
        return cls(domains, lines)

    @classmethod
    def from_wkt(cls, domains: dict[str, tuple[str, str]],
                 lines: dict[str, tuple[str, str]] | None = None) -> "CrossSection":
        """From ``domains = {name: (wkt POLYGON, material)}``, ``lines = {name: (wkt LINESTRING, role)}``."""
        doms = []
        for name, (wkt, material) in domains.items():
            geom = _read_wkt(wkt, f"domain {name!r}")
            if geom.geom_type != "Polygon":
                raise SectionError(f"domain {name!r}: WKT is {geom.geom_type}; use POLYGON")
            doms.append(Domain(name, geom, material))
        lns = []
        for name, (wkt, role) in (lines or {}).items():
            geom = _read_wkt(wkt, f"line {name!r}")
            if geom.geom_type != "LineString":
                raise SectionError(f"line {name!r}: WKT is {geom.geom_type}; use LINESTRING")
            lns.append(SectionLine(name, role, shapely.get_coordinates(geom)))
        return cls(doms, lns)


def _list_of_dicts(value, key: str) -> list:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise SectionError(f"'{key}' must be a list of objects (one per {key[:-1]})")
    return value


def _points(value, what: str, min_points: int) -> np.ndarray:
    """(k, 2) float array of finite [x, y] points, at least ``min_points``."""
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SectionError(f"{what} must be a list of [x, y] numbers in m") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < min_points:
        raise SectionError(f"{what} must be a list of >= {min_points} [x, y] points")
    if not np.isfinite(pts).all():
        raise SectionError(f"{what} has a non-finite coordinate (NaN or infinity); give numbers")
    return pts


def _require_keys(d: dict, keys, what: str):
    missing = [k for k in keys if k not in d]
    if missing:
        raise SectionError(f"{what}: missing key(s) {missing}")


def _read_wkt(wkt: str, what: str):
    try:
        return shapely.from_wkt(wkt)
    except Exception as exc:  # shapely.errors.GEOSException
        raise SectionError(f"{what}: cannot parse WKT ({exc}); write e.g. 'POLYGON ((0 0, 10 0, 10 5, 0 0))'") from None


MAX_COORDINATE = 1e8
"""m: larger coordinates are not a cross-section (UTM northings stay below 1e7 m)."""

DEGREE_EXTENT = 5.0
"""A section whose coordinates all fit longitude/latitude ranges and span less than this is
read as degrees: 5° is over 500 km, 5 m a laboratory slope, not a landslide cross-section."""


def looks_like_degrees(xy) -> bool:
    """Whether the (k, 2) coordinates of a whole section look like longitude/latitude."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    if not len(xy) or not np.isfinite(xy).all():
        return False
    extent = float(np.max(xy.max(axis=0) - xy.min(axis=0)))
    return bool(np.all(np.abs(xy[:, 0]) <= 180) and np.all(np.abs(xy[:, 1]) <= 90)
                and extent < DEGREE_EXTENT)


def validate(section: CrossSection, materials: set[str] | None = None,
             support_tolerance: float | None = None) -> None:
    """Check a section before any work; raise :class:`SectionError` listing every problem.

    Checks: unique names; >= 2 points per line, finite coordinates; coordinates that look like
    degrees; polygon validity (``shapely.is_valid_reason``) and non-zero area; materials in
    ``materials`` (when given); overlapping domains (intersection area > 1e-6 of the smaller);
    support: every domain's lower boundary must rest on a line or another domain (see
    :func:`unsupported_points`; tolerance default 1e-4 of the section extent).
    """
    problems: list[str] = []
    names = [d.name for d in section.domains] + [ln.name for ln in section.lines]
    for n in dict.fromkeys(n for n in names if names.count(n) > 1):
        problems.append(f"duplicate name {n!r} ({names.count(n)} features): every domain and line "
                        "needs a unique name; rename all but one")
    if not section.domains and not section.lines:
        raise SectionError("the section is empty: give at least one domain or line")

    for ln in section.lines:
        if len(ln.points) < 2:
            problems.append(f"line {ln.name!r} has {len(ln.points)} point(s); a line needs at least 2")
        elif not np.all(np.isfinite(ln.points)):
            problems.append(f"line {ln.name!r} has non-finite coordinates; fix its points")

    xy = section._all_coordinates()
    if len(xy) and np.isfinite(xy).all() and np.abs(xy).max() > MAX_COORDINATE:
        raise SectionError(f"a coordinate is {np.abs(xy).max():.3g} m from the origin, beyond "
                           f"{MAX_COORDINATE:.0e} m; give projected metres (shift the section "
                           "near the origin if needed)")
    if len(xy) and np.all(np.isfinite(xy)):
        extent = float(np.max(xy.max(axis=0) - xy.min(axis=0)))
        if looks_like_degrees(xy):
            problems.append(
                f"the coordinates (extent {extent:.3g}) look like longitude/latitude in degrees; "
                f"reproject to metres (e.g. UTM) with x along the section and y up")
    else:
        extent = 1.0

    valid_domains = []
    for d in section.domains:
        if not isinstance(d.polygon, shapely.Polygon):
            problems.append(f"domain {d.name!r} is a {d.polygon.geom_type}; give a single Polygon")
            continue
        if not np.isfinite(shapely.get_coordinates(d.polygon)).all():
            problems.append(f"domain {d.name!r} has a non-finite vertex (NaN or infinity); give "
                            "numbers for every vertex")
            continue
        if shapely.convex_hull(d.polygon).area <= 0:
            problems.append(f"domain {d.name!r} has zero area; give at least 3 non-collinear vertices")
            continue
        if not shapely.is_valid(d.polygon):
            reason = shapely.is_valid_reason(d.polygon)
            fix = ("fix the ring so it does not cross itself (reorder its vertices around the "
                   "outline, or split it in two)" if "elf-intersection" in reason else
                   "remove repeated or collinear vertices" if "few points" in reason else
                   "redraw the polygon (one outer ring, holes inside it)")
            problems.append(f"domain {d.name!r} has an invalid polygon ({reason}); {fix}")
            continue
        valid_domains.append(d)
        if materials is not None and d.material not in materials:
            problems.append(f"domain {d.name!r} uses unknown material {d.material!r}; "
                            f"known materials are {sorted(materials)}: add it or fix the name")

    for i, a in enumerate(valid_domains):
        for b in valid_domains[i + 1:]:
            inter = shapely.intersection(a.polygon, b.polygon).area
            if inter > 1e-6 * min(a.polygon.area, b.polygon.area):
                problems.append(
                    f"domains {a.name!r} and {b.name!r} overlap ({inter:.3g} m²); "
                    f"make them share an edge instead (snap the common boundary)")

    if not problems:
        tol = 1e-4 * extent if support_tolerance is None else float(support_tolerance)
        for d in valid_domains:
            bad = unsupported_points(section, d.name, tol)
            if len(bad):
                x, y = bad[np.argmin(bad[:, 1])]
                problems.append(
                    f"domain {d.name!r} is not supported from below near ({x:.6g}, {y:.6g}) "
                    f"({len(bad)} boundary sample point(s)): grains could fall out; its lower "
                    f"boundary must rest on a line (e.g. the rupture surface) or on another domain "
                    f"within {tol:.3g} m: add a line along its base or extend the domain below it")
    if problems:
        raise SectionError("invalid cross-section:\n  - " + "\n  - ".join(problems))


def unsupported_points(section: CrossSection, name: str, tolerance: float,
                       samples_per_extent: int = 400) -> np.ndarray:
    """Points of a domain's lower boundary that nothing supports, (k, 2) m.

    Criterion: sample every edge of the polygon (exterior and holes) at spacing <= extent/400 (at
    least 2 interior points per edge). For a sample on an edge whose outward normal points down
    (n_y < -1e-6), the probe point q = p + (tolerance/2) n just below the boundary must lie within
    ``tolerance`` of a section line or of another domain. Vertical and upward-facing edges need no
    support.
    """
    dom = section.domain(name)
    poly = orient(dom.polygon, 1.0)  # exterior CCW, holes CW: outward normal is to the right
    others = [d.polygon for d in section.domains if d.name != name]
    others += [ln.geometry for ln in section.lines if len(ln.points) >= 2]
    support = shapely.union_all(others) if others else None
    if support is not None:
        shapely.prepare(support)
    xmin, ymin, xmax, ymax = poly.bounds
    spacing = max(xmax - xmin, ymax - ymin) / samples_per_extent
    probes = []
    for ring in [poly.exterior, *poly.interiors]:
        c = np.asarray(ring.coords)
        a, b = c[:-1], c[1:]
        edge = b - a
        length = np.hypot(edge[:, 0], edge[:, 1])
        ok = length > 0
        a, edge, length = a[ok], edge[ok], length[ok]
        normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / length[:, None]  # right = outward
        down = normal[:, 1] < -1e-6
        for ai, ei, li, ni in zip(a[down], edge[down], length[down], normal[down]):
            k = max(2, int(math.ceil(li / spacing)))
            t = (np.arange(k) + 0.5) / k
            probes.append(ai + t[:, None] * ei + 0.5 * tolerance * ni)
    if not probes:
        return np.zeros((0, 2))
    q = np.concatenate(probes)
    if support is None:
        return q
    dist = shapely.distance(shapely.points(q), support)
    return q[dist > tolerance]


# ---------------------------------------------------------------------------- reference
def reference_section(n_layers: int = 5, layer_thickness: float = 10.0,
                      material: str = "rock") -> CrossSection:
    """The simplified Jiufengershan section of SPEC §6 ("Reference section").

    ``SR`` (0, 537.4) → (1400, 0); ``n_layers`` layers ``L1`` (bottom) … each ``layer_thickness``
    m thick normal to SR; closed upslope by ``HS`` normal to SR at (0, 537.4) and downslope by the
    buttress ``BF`` (1400, 0) → (1470, 60); ``SS`` (1470, 60) → (1900, −60) → (2700, −60) →
    (3300, 120).
    """
    a = np.array([0.0, 537.4])
    b = np.array([1400.0, 0.0])
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])  # upward normal to SR
    bf_end = np.array([1470.0, 60.0])
    bf = (bf_end - b) / np.linalg.norm(bf_end - b)
    total = n_layers * layer_thickness
    if total / float(bf @ n) > np.linalg.norm(bf_end - b):
        raise SectionError("the slab is thicker than the buttress BF is tall; use thinner layers")
    domains = []
    for k in range(n_layers):
        s0, s1 = k * layer_thickness, (k + 1) * layer_thickness
        ring = [a + s0 * n, b + s0 / float(bf @ n) * bf, b + s1 / float(bf @ n) * bf, a + s1 * n]
        domains.append(Domain(f"L{k + 1}", shapely.Polygon(ring), material))
    lines = [
        SectionLine("SR", "rupture_surface", np.array([a, b])),
        SectionLine("BF", "buttress", np.array([b, bf_end])),
        SectionLine("SS", "separation_surface",
                    np.array([[1470.0, 60.0], [1900.0, -60.0], [2700.0, -60.0], [3300.0, 120.0]])),
        SectionLine("HS", "wall", np.array([a, a + 1.2 * total * n])),
    ]
    return CrossSection(domains, lines)
