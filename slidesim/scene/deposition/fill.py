"""Filling the domains of a section: :func:`deposit` (every domain, bottom-up) and one domain
at a time in batches of drawn diameters."""

from __future__ import annotations

import math

import numpy as np
import shapely

from slidesim.scene.crosssection import CrossSection, SectionError, validate
from slidesim.scene.deposition.kernel_place import _deposit_kernel, _start
from slidesim.scene.deposition.layout import (_MAX_CELLS, _NEED_MORE, _OVERFLOW, Packing, _Grid,
                                             _Params, _State, _Walls)
from slidesim.scene.deposition.walls import _bin_segments, _domain_walls, _segment_pairs


def deposit(section: CrossSection, distributions: dict, seed: int, *, gap: float = 0.0,
            solid_fraction: float | None = None, max_misses: int = 20,
            materials: set[str] | None = None) -> Packing:
    """Fill every domain of ``section`` by geometric deposition (SPEC §4, thesis 3.2.2).

    ``distributions``: domain name → size distribution (``slidesim.scene.sizes``), one per domain.
    ``seed``: domain k draws from ``numpy.random.default_rng([seed, k])`` (k its index in the
    section), so a domain's deposit does not depend on the others. ``gap`` (m): clearance kept
    between objects. Stopping: with ``solid_fraction`` the domain stops once its disk area reaches
    that fraction of the polygon area; otherwise (default) it is filled until ``max_misses``
    consecutive draws find no valid position (draws that do not fit are discarded, which slightly
    favours small grains in the last pockets) or nothing can be touched any more.
    The section is validated first (:func:`validate`).
    """
    validate(section, materials=materials)
    names = section.domain_names
    missing = [n for n in names if n not in distributions]
    extra = [n for n in distributions if n not in names]
    if missing or extra:
        raise SectionError(
            f"distributions must name every domain exactly: missing {missing}, unknown {extra}; "
            f"domains are {names}")
    if gap < 0:
        raise ValueError(f"gap must be >= 0 m, got {gap}")
    if solid_fraction is not None and not 0 < solid_fraction < 1:
        raise ValueError(f"solid_fraction must be in (0, 1), got {solid_fraction}")
    if max_misses < 1:
        raise ValueError("max_misses must be >= 1")

    order = sorted(range(len(names)), key=lambda k: (section.domains[k].polygon.bounds[1], k))
    xs, rs, doms = [], [], []
    fractions, misses = {}, {}
    for k in order:
        dom = section.domains[k]
        dist = distributions[dom.name]
        rng = np.random.default_rng([int(seed), k])
        x, r, m = _deposit_domain(section, dom.name, dist, rng, gap, solid_fraction, max_misses)
        xs.append(x)
        rs.append(r)
        doms.append(np.full(len(r), k, np.int32))
        fractions[dom.name] = float(np.sum(np.pi * r * r) / dom.polygon.area)
        misses[dom.name] = m
    return Packing(np.concatenate(xs).reshape(-1, 2), np.concatenate(rs), np.concatenate(doms),
                   list(names), fractions, misses)


def _deposit_domain(section, name, dist, rng, gap, solid_fraction, max_misses):
    r_min, r_max = 0.5 * dist.d_min, 0.5 * dist.d_max
    h = 2.0 * (r_max + gap)
    reach = 2.0 * (r_max + gap)
    seg_a, seg_b, sided, vertices, vseg, poly = _domain_walls(section, name, reach)
    xmin, ymin, xmax, ymax = poly.bounds
    pad = 3.0 * h
    nx = int(math.ceil((xmax - xmin + 2 * pad) / h))
    ny = int(math.ceil((ymax - ymin + 2 * pad) / h))
    if nx * ny > _MAX_CELLS:
        raise SectionError(
            f"domain {name!r}: {nx}×{ny} cells of {h:.3g} m is too fine a grid for the grains "
            f"(d_max {dist.d_max} m); use larger grains or split the domain")
    grid = _Grid(float(xmin - pad), float(ymin - pad), float(h), nx, ny)
    cell_start, cell_ids = _bin_segments(seg_a, seg_b, grid, h * (0.5 + 0.5 * math.sqrt(2.0)) * (1 + 1e-9))
    pi, pj = _segment_pairs(seg_a, seg_b, 2.0 * (r_max + gap) * (1 + 1e-9))
    centres_x = grid.x0 + (np.arange(nx) + 0.5) * h
    centres_y = grid.y0 + (np.arange(ny) + 0.5) * h
    cxx, cyy = np.meshgrid(centres_x, centres_y, indexing="ij")  # cell index gx * ny + gy
    inside = shapely.contains_xy(poly, cxx.ravel(), cyy.ravel()).astype(np.int8)
    has_edge = np.zeros(nx * ny, bool)
    owner = np.repeat(np.arange(nx * ny), np.diff(cell_start))
    has_edge[owner[sided[cell_ids] == 1]] = True
    inside[has_edge] = -1
    walls = _Walls(seg_a, seg_b, sided, cell_start, cell_ids, pi, pj, inside)

    nv = len(vertices)
    cap = nv + int(poly.area / (math.pi * r_min * r_min)) + 16
    st = _State(
        x=np.zeros((cap, 2)), r=np.zeros(cap), kind=np.zeros(cap, np.int8),
        vseg=np.full((cap, 2), -1, np.int64),
        head_all=np.full(nx * ny, -1, np.int64), next_all=np.full(cap, -1, np.int64),
        head_act=np.full(nx * ny, -1, np.int64), anext=np.full(cap, -1, np.int64),
        aprev=np.full(cap, -1, np.int64), active=np.zeros(cap, np.bool_),
        rhead=np.full(ny, -1, np.int64), rnext=np.full(cap, -1, np.int64),
        rprev=np.full(cap, -1, np.int64), act_list=np.zeros(cap, np.int64), act_pos=np.zeros(cap, np.int64),
        seg_stamp=np.zeros(len(seg_a), np.int64), counters=np.zeros(5, np.int64),
        area=np.zeros(1))
    st.x[:nv] = vertices
    st.kind[:nv] = 1
    st.vseg[:nv] = vseg
    target = np.inf if solid_fraction is None else solid_fraction * poly.area
    params = _Params(float(r_min), float(gap), 1e-10, int(max_misses), float(target))
    _start(nv, st, walls, grid, params)

    batch = max(64, int(poly.area / dist.mean_area_by_number()) + 64)
    while True:
        radii = 0.5 * dist.sample(batch, rng)
        _, status = _deposit_kernel(radii, st, walls, grid, params)
        if status == _OVERFLOW:  # pragma: no cover - excluded by the area bound
            raise RuntimeError(f"domain {name!r}: disk capacity {cap} exceeded")
        if status != _NEED_MORE:
            break
        batch = max(64, batch // 4)
    n = int(st.counters[0])
    return st.x[nv:n].copy(), st.r[nv:n].copy(), int(st.counters[2])
