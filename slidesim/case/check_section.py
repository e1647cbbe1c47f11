"""Cross-checks of `section`: its form, names and materials, its geometry (through
:mod:`slidesim.scene.crosssection`) and each domain's extent against its grains."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from slidesim.case.model import Case
from slidesim.case.problems import Problem, _closest
from slidesim.case.section_spec import SectionSpec

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.scene.crosssection import CrossSection


def _names_and_attr(collection: Any, attr: str) -> dict[str, Any]:
    """name → attribute for a CrossSection's domains or lines (list or mapping)."""
    out: dict[str, Any] = {}
    if collection is None:
        return out
    items = collection.items() if isinstance(collection, dict) else [(None, v) for v in collection]
    for key, item in items:
        name = key
        if name is None:
            name = item.get("name") if isinstance(item, dict) else getattr(item, "name", None)
        value = item.get(attr) if isinstance(item, dict) else getattr(item, attr, None)
        if name is not None:
            out[str(name)] = value
    return out


def _check_section(case: Case, problems: list[Problem]) -> CrossSection | None:
    """Form of `section`, names, and its geometry through slidesim.scene.crosssection; the
    loaded cross-section, or None where a problem stopped it from loading."""
    sec = case.section
    inline = sec.domains is not None or sec.lines is not None
    if sec.file is not None and inline:
        problems.append(Problem("section", "both `file` and inline `domains`/`lines` are given",
                                "keep either file: or domains: with lines:"))
        return None
    if sec.file is None and not inline:
        problems.append(Problem("section", "no geometry: neither `file` nor `domains`/`lines`",
                                "add file: PATH.geojson, or inline domains: and lines:"))
        return None
    if sec.file is None and (sec.lines_file or sec.domains_layer or sec.lines_layer or sec.fields):
        problems.append(Problem("section", "lines_file, domains_layer, lines_layer and fields "
                                "go with `file`", "add file: or remove them"))
        return None
    if sec.file is not None:
        for key in ("file", "lines_file"):
            if getattr(sec, key) is None:
                continue
            path = case.path_of(getattr(sec, key))
            if path.is_dir():
                problems.append(Problem(f"section.{key}", f"{path} is a folder, not a section "
                                        "file", "give the .geojson, .gpkg, .dxf or .wkt file "
                                        "inside it"))
                return None
            if not path.is_file():
                problems.append(Problem(f"section.{key}", f"file not found: {path}",
                                        "give a path relative to the case file"))
                return None
    else:
        if not sec.domains:
            problems.append(Problem("section.domains", "no domains", "add at least one domain"))
        if not sec.lines:
            problems.append(Problem("section.lines", "no lines", "add the lines of the box"))
        if not sec.domains or not sec.lines:
            return None
        seen: set[str] = set()
        for i, dom in enumerate(sec.domains):
            if dom.name in seen:
                problems.append(Problem(f"section.domains[{i}].name", f"duplicate name '{dom.name}'",
                                        "give every domain a unique name"))
            seen.add(dom.name)
        for i, line in enumerate(sec.lines):
            if line.name in seen:
                problems.append(Problem(f"section.lines[{i}].name", f"duplicate name '{line.name}'",
                                        "give every domain and line a unique name"))
            seen.add(line.name)
        known = list(case.materials)
        for i, dom in enumerate(sec.domains):
            if dom.material not in case.materials:
                problems.append(Problem(
                    f"section.domains[{i}].material",
                    f"unknown material '{dom.material}' for domain '{dom.name}'; known materials: "
                    f"{', '.join(known)}",
                    f"add materials.{dom.material} or use one of the known materials"
                    f"{_closest(dom.material, known)}",
                ))
        case._domain_materials = {d.name: d.material for d in sec.domains}
        case._line_roles = {line.name: line.role for line in sec.lines}
        _check_extent_inline(case, problems)

    try:
        from slidesim.scene import crosssection
    except ImportError as exc:  # the geometry module is part of the package
        problems.append(Problem("section", f"cannot check the geometry: {exc}",
                                "install slidesim completely (slidesim.scene.crosssection)"))
        return None
    spec = sec.model_dump(mode="json", exclude_none=True)
    try:
        from slidesim.scene import section_files

        roles = {name: spec_.role for name, spec_ in case.lines.items() if spec_.role}
        cs = section_files.load_section(spec, case.base_dir, line_roles=roles)
        # Inline materials were checked above with exact paths; let validate() see them as known
        # so the same mistake is not reported twice.
        materials = set(case.materials)
        if sec.domains:
            materials |= {d.material for d in sec.domains}
        crosssection.validate(cs, materials=materials)
    except crosssection.SectionError as exc:
        items = [s.strip().removeprefix("- ").strip() for s in str(exc).splitlines()]
        items = [s for s in items if s and not (s.endswith(":") and len(items) > 1)]
        mentions_degrees = False
        reported = any(p.path.startswith("section") and "duplicate name" in p.message
                       for p in problems)
        if reported:
            items = [s for s in items if not s.startswith("duplicate name")]  # reported above
        for item in items or ([] if reported else [str(exc)]):
            message, sep, fix = item.partition("; ")
            if not sep:
                message, fix = item, _section_fix(item)
            mentions_degrees |= "degree" in message
            problems.append(Problem(_section_item_path(sec, message), message, fix))
        if mentions_degrees:  # the section-level check says it better than the per-domain one
            problems[:] = [p for p in problems
                           if not (p.path.startswith("section.domains") and "degrees" in p.message)]
        return None
    if sec.file is not None:
        case._domain_materials = {
            k: (v if v is not None else k)
            for k, v in _names_and_attr(getattr(cs, "domains", None), "material").items()
        }
        case._line_roles = {
            k: (v if v is not None else "wall")
            for k, v in _names_and_attr(getattr(cs, "lines", None), "role").items()
        }
        _check_extent_file(case, cs, problems)
    return cs


def _section_item_path(sec: SectionSpec, message: str) -> str:
    """``section.domains[i]`` / ``section.lines[i]`` for an inline feature named in a message."""
    for kind, items in (("domain", sec.domains), ("line", sec.lines)):
        for i, item in enumerate(items or []):
            if message.startswith((f"{kind} '{item.name}'", f"{kind}s '{item.name}'")):
                return f"section.{kind}s[{i}]." + ("polygon" if kind == "domain" else "points")
    return "section.file" if sec.file is not None else "section"


def _section_fix(message: str) -> str:
    low = message.lower()
    if "wkt" in low:
        return "write the geometry as WKT, e.g. POLYGON ((0 0, 10 0, 10 5, 0 0))"
    if "non-finite" in low or "nan" in low:
        return "give a finite number (not NaN or infinity) for every coordinate"
    if "zero area" in low:
        return "give at least 3 non-collinear vertices"
    if "overlap" in low:
        return "make the domains share edges without overlapping (offset or clip one polygon)"
    if "self" in low or "valid" in low or "ring" in low:
        return "redraw the polygon so its outline does not cross itself (order the vertices " \
               "around the outline)"
    if "material" in low:
        return "add the material under materials: or correct the domain's material name"
    if "degree" in low or "metre" in low or "meter" in low:
        return "project the section to metres (x along the slide direction, y up)"
    return "correct the section geometry"


_DEGREE_HINT = (
    "project the section to metres (e.g. UTM, then x along the slide direction, y up); "
    "coordinates in degrees of longitude/latitude are not metres"
)


def _extent_problem(path: str, name: str, width: float, height: float, d_max: float,
                    coords_like_degrees: bool) -> Problem | None:
    if max(width, height) >= d_max:
        return None
    msg = (f"domain '{name}' is {width:.3g} m × {height:.3g} m, smaller than one grain "
           f"(d_max_m = {d_max:g} m)")
    if coords_like_degrees:
        msg += "; the coordinates look like degrees, not metres"
    return Problem(path, msg, _DEGREE_HINT if coords_like_degrees
                   else "enlarge the domain or use smaller grains")


def _check_extent_inline(case: Case, problems: list[Problem]) -> None:
    from slidesim.scene.crosssection import looks_like_degrees

    sec = case.section
    like_deg = looks_like_degrees([p for d in sec.domains or [] for p in d.polygon]
                                  + [p for ln in sec.lines or [] for p in ln.points])
    for i, dom in enumerate(case.section.domains or []):
        mat = case.materials.get(dom.material)
        if mat is None:
            continue
        xs = [p[0] for p in dom.polygon]
        ys = [p[1] for p in dom.polygon]
        p = _extent_problem(f"section.domains[{i}].polygon", dom.name, max(xs) - min(xs),
                            max(ys) - min(ys), mat.grains.d_max_m, like_deg)
        if p is not None:
            problems.append(p)


def _check_extent_file(case: Case, cs: Any, problems: list[Problem]) -> None:
    from slidesim.scene.crosssection import looks_like_degrees

    like_deg = looks_like_degrees(cs._all_coordinates())
    polygons = _names_and_attr(getattr(cs, "domains", None), "polygon")
    for name, poly in polygons.items():
        mat = case.materials.get(case._domain_materials.get(name, ""))
        bounds = getattr(poly, "bounds", None)
        if mat is None or bounds is None or len(bounds) != 4:
            continue
        x0, y0, x1, y1 = bounds
        p = _extent_problem("section", name, x1 - x0, y1 - y0, mat.grains.d_max_m, like_deg)
        if p is not None:
            problems.append(p)
