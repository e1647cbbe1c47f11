"""Cross-sections from files as GIS and CAD tools write them: GeoJSON, WKT, GeoPackage, DXF.

A section file holds polygons (the granular domains) and polylines (the named lines of the box),
in projected metres with x along the slide direction and y up (docs/sections.md gives a QGIS
recipe). What each reader accepts:

- **GeoJSON** (``.geojson``, ``.json``; QGIS "Export ▸ Save Features As ▸ GeoJSON"): features
  with a Polygon or LineString geometry, or a Multi* one of a single part. Attributes ``name``,
  ``material`` (domains; default: the name) and ``role`` (lines; default: the case's
  ``lines.NAME.role``, else ``wall``); a ``kind`` attribute (``domain``/``line``) is optional,
  the geometry type decides without it. Z (and M) values are dropped with a note. The legacy
  ``crs`` member QGIS writes is read: a geographic CRS is refused.
- **WKT** (``.wkt``): the line format of :mod:`slidesim.scene.crosssection`.
- **GeoPackage** (``.gpkg``, optional extra ``gis``: pyogrio): the polygons and lines of every
  layer, or of ``domains_layer`` / ``lines_layer``; the layer's CRS is checked.
- **DXF** (``.dxf``, optional extra ``cad``: ezdxf): closed polylines are domains named by their
  CAD layer (material: the layer name), open polylines and lines are named lines, joined per
  layer; ``$INSUNITS`` millimetres, centimetres, inches or feet are converted to metres.

The domains and the lines may come from two files (``file`` and ``lines_file``). Attribute names
other than name/material/role are mapped with ``fields``. Every problem is a
:class:`~slidesim.scene.crosssection.SectionError` naming the file, the feature and the fix.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import shapely

from slidesim.scene.crosssection import (LINE_ROLES, CrossSection, Domain, SectionError,
                                         SectionLine)

FIELDS = {"name": "name", "material": "material", "role": "role", "kind": "kind"}
"""Default attribute names of a feature (``section.fields`` maps others onto them)."""

GEOGRAPHIC_EPSG = frozenset({4326, 4258, 4269, 4283, 4490, 4617, 4674, 4167, 4019, 4030, 4612,
                             6318, 7844, 4979, 4937})
"""Common geographic (degree) CRSs, used when pyproj is not installed to tell them apart."""

_DXF_UNITS = {0: (1.0, None), 1: (0.0254, "inches"), 2: (0.3048, "feet"), 4: (1e-3, "millimetres"),
              5: (1e-2, "centimetres"), 6: (1.0, None), 7: (1e3, "kilometres")}
"""DXF $INSUNITS code → (metres per unit, name to report when converted)."""


# ------------------------------------------------------------------------------ text and JSON
def read_text(path) -> str:
    """The text of a section file (UTF-8, a byte-order mark allowed)."""
    path = Path(path)
    if path.is_dir():
        raise SectionError(f"{str(path)!r} is a folder; give the section file inside it")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise SectionError(f"cannot read section file {str(path)!r}: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SectionError(f"section file {path.name!r} is not UTF-8 text (byte {exc.start}); "
                           "export it again as UTF-8 GeoJSON or WKT") from None


def read_json(path) -> object:
    """Parsed JSON of a section file, with the line and column of a syntax error."""
    text = read_text(path)
    if not text.strip():
        raise SectionError(f"section file {Path(path).name!r} is empty; export the section again")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SectionError(f"section file {Path(path).name!r} is not valid JSON ({exc.msg} at "
                           f"line {exc.lineno}, column {exc.colno}); export it again as GeoJSON "
                           "(a truncated or hand-edited file?)") from None


# ------------------------------------------------------------------------------------- CRS
def check_crs(crs: str | None, where: str) -> None:
    """Refuse a geographic CRS (degrees): the section must be in a metric, section-local frame."""
    if not crs:
        return
    geographic = None
    try:
        import pyproj  # optional: the exact answer for any CRS

        geographic = pyproj.CRS.from_user_input(crs).is_geographic
    except ImportError:
        pass
    except Exception:  # noqa: BLE001 — pyproj raises CRSError subclasses; fall back below
        geographic = None
    if geographic is None:
        text = str(crs).upper()
        code = re.search(r"EPSG\D*(\d+)\s*$", text)
        geographic = "CRS84" in text or (code is not None and int(code.group(1)) in GEOGRAPHIC_EPSG)
    if geographic:
        raise SectionError(f"{where}: the CRS {crs} is geographic (degrees); reproject the "
                           "section to a metric CRS (e.g. the UTM zone) and shift it to a "
                           "section-local frame (x along the slide direction, y up)")


def _legacy_crs(data: dict) -> str | None:
    crs = data.get("crs")
    if isinstance(crs, dict):
        props = crs.get("properties")
        if isinstance(props, dict) and isinstance(props.get("name"), str):
            return props["name"]
    return None


# ------------------------------------------------------------------------------- geometries
def _single_part(geom, what: str, notes: list[str]):
    """A Polygon or LineString from a (Multi)geometry, Z dropped with a note."""
    if shapely.has_z(geom):
        geom = shapely.force_2d(geom)
        notes.append(f"{what}: Z coordinates dropped (the section is the x–y plane)")
    if geom.geom_type in ("MultiPolygon", "MultiLineString"):
        parts = list(geom.geoms)
        if geom.geom_type == "MultiLineString" and len(parts) > 1:
            merged = shapely.line_merge(geom)
            if merged.geom_type == "LineString":
                notes.append(f"{what}: {len(parts)} parts joined end to end into one line")
                return merged
        if len(parts) != 1:
            kind = "polygon" if geom.geom_type == "MultiPolygon" else "line"
            raise SectionError(f"{what}: a {geom.geom_type} of {len(parts)} separate parts; give "
                               f"each {kind} its own feature and name (QGIS: Vector ▸ Geometry "
                               "Tools ▸ Multipart to Singleparts)")
        geom = parts[0]
    if not np.isfinite(shapely.get_coordinates(geom)).all():
        raise SectionError(f"{what}: a non-finite coordinate (NaN or infinity)")
    return geom


def _geojson_shape(geometry, what: str):
    if not isinstance(geometry, dict) or "type" not in geometry:
        raise SectionError(f"{what}: no geometry (give a Polygon or LineString)")
    try:
        return shapely.geometry.shape(geometry)
    except Exception as exc:  # noqa: BLE001 — shapely raises many types on malformed input
        raise SectionError(f"{what}: malformed {geometry.get('type')} geometry ({exc}); a polygon "
                           "ring needs >= 4 [x, y] numbers, the last equal to the first") from None


class _Collector:
    """Domains and lines gathered from features, with their notes."""

    def __init__(self, fields: dict | None, line_roles: dict | None):
        self.fields = {**FIELDS, **(fields or {})}
        self.line_roles = line_roles or {}
        self.domains: list[Domain] = []
        self.lines: list[SectionLine] = []
        self.notes: list[str] = []

    def add(self, geom, props: dict, default_name: str, want: str | None = None) -> None:
        f = self.fields
        name = props.get(f["name"])
        name = default_name if name in (None, "") else str(name)
        kind = props.get(f["kind"])
        if kind not in (None, "", "domain", "line"):
            raise SectionError(f"feature {name!r}: property '{f['kind']}' must be 'domain' or "
                               f"'line', got {kind!r}")
        geom = _single_part(geom, f"feature {name!r}", self.notes)
        by_type = {"Polygon": "domain", "LineString": "line"}.get(geom.geom_type)
        kind = kind or by_type or want
        if kind == "domain":
            if geom.geom_type != "Polygon":
                raise SectionError(f"domain {name!r}: geometry is {geom.geom_type}; use a Polygon")
            material = props.get(f["material"])
            self.domains.append(Domain(name, geom, name if material in (None, "") else str(material)))
        elif kind == "line":
            if geom.geom_type != "LineString":
                raise SectionError(f"line {name!r}: geometry is {geom.geom_type}; use a LineString")
            role = props.get(f["role"]) or self.line_roles.get(name)
            if role in (None, ""):
                raise SectionError(f"line {name!r}: add a '{f['role']}' property (e.g. "
                                   f"{', '.join(LINE_ROLES)}) or set lines.{name}.role in the case")
            self.lines.append(SectionLine(name, str(role), shapely.get_coordinates(geom)))
        else:
            raise SectionError(f"feature {name!r}: a {geom.geom_type} is neither a domain "
                               "(Polygon) nor a line (LineString)")

    def section(self) -> CrossSection:
        return CrossSection(self.domains, self.lines, notes=self.notes)


# ------------------------------------------------------------------------------------ readers
def _read_geojson(data, where: str, out: _Collector, want: str | None = None) -> None:
    if not isinstance(data, dict):
        raise SectionError(f"{where}: expected a GeoJSON FeatureCollection object, got a JSON "
                           f"{type(data).__name__}")
    if data.get("type") != "FeatureCollection":
        raise SectionError(f"{where}: a GeoJSON section must be a FeatureCollection of "
                           "Polygon/LineString features")
    check_crs(_legacy_crs(data), where)
    features = data.get("features", [])
    if not isinstance(features, list):
        raise SectionError(f"{where}: GeoJSON 'features' must be a list of Feature objects")
    for i, feat in enumerate(features):
        if not isinstance(feat, dict):
            raise SectionError(f"feature #{i}: expected a GeoJSON Feature object, got "
                               f"{type(feat).__name__}")
        props = feat.get("properties") or {}
        if not isinstance(props, dict):
            raise SectionError(f"feature #{i}: 'properties' must be an object")
        name = props.get(out.fields["name"], f"feature #{i}")
        out.add(_geojson_shape(feat.get("geometry"), f"feature {name!r}"), props,
                f"feature #{i}", want)


def from_geojson(path_or_dict, fields: dict | None = None,
                 line_roles: dict | None = None) -> CrossSection:
    """A section from a GeoJSON FeatureCollection (a path or the parsed dict)."""
    out = _Collector(fields, line_roles)
    if isinstance(path_or_dict, (str, Path)):
        _read_geojson(read_json(path_or_dict), f"section file {Path(path_or_dict).name!r}", out)
    else:
        _read_geojson(path_or_dict, "GeoJSON section", out)
    return out.section()


def from_wkt_file(path) -> CrossSection:
    """From a ``*.wkt`` text file (the format in :mod:`slidesim.scene.crosssection`)."""
    domains: dict[str, tuple[str, str]] = {}
    lines: dict[str, tuple[str, str]] = {}
    names = []
    for k, raw in enumerate(read_text(path).splitlines(), start=1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        parts = text.split(None, 3)
        if len(parts) < 4 or parts[0] not in ("domain", "line"):
            raise SectionError(f"{path}:{k}: expected 'domain <name> <material> POLYGON (...)' or "
                               f"'line <name> <role> LINESTRING (...)'")
        kind, name, attr, wkt = parts
        names.append(name)
        (domains if kind == "domain" else lines)[name] = (wkt, attr)
    for n in names:
        if names.count(n) > 1:
            raise SectionError(f"duplicate name {n!r}: every domain and line needs a unique name; "
                               "rename all but one")
    return CrossSection.from_wkt(domains, lines)


def _optional(module: str, extra: str, suffix: str):
    try:
        return __import__(module)
    except ImportError:
        raise SectionError(f"reading {suffix} sections needs the optional package {module}: "
                           f"pip install 'slidesim[{extra}]' (or export the section as "
                           "GeoJSON)") from None


def from_geopackage(path, domains_layer: str | None = None, lines_layer: str | None = None,
                    fields: dict | None = None, line_roles: dict | None = None) -> CrossSection:
    """A section from the layers of a GeoPackage (read with pyogrio, the ``gis`` extra)."""
    pyogrio = _optional("pyogrio", "gis", ".gpkg")
    out = _Collector(fields, line_roles)
    try:
        available = [str(row[0]) for row in pyogrio.list_layers(path)]
    except Exception as exc:  # noqa: BLE001 — GDAL errors for a corrupt file
        raise SectionError(f"cannot read GeoPackage {Path(path).name!r}: {exc}") from None
    wanted = [(domains_layer, "domain"), (lines_layer, "line")]
    if domains_layer is None and lines_layer is None:
        wanted = [(layer, None) for layer in available]
    for layer, want in wanted:
        if layer is None:
            continue
        if layer not in available:
            raise SectionError(f"GeoPackage {Path(path).name!r} has no layer {layer!r}; layers: "
                               f"{', '.join(available)}")
        meta, _, wkb, field_data = pyogrio.raw.read(path, layer=layer)
        check_crs(meta.get("crs"), f"layer {layer!r}")
        columns = dict(zip(meta["fields"], field_data))
        for i, blob in enumerate(wkb):
            if blob is None:
                raise SectionError(f"layer {layer!r}, feature #{i}: no geometry")
            props = {k: (None if v is None else v[i]) for k, v in columns.items()}
            props = {k: (v.item() if hasattr(v, "item") else v) for k, v in props.items()}
            out.add(shapely.from_wkb(blob), props, f"{layer}#{i}", want)
    return out.section()


def from_dxf(path, line_roles: dict | None = None) -> CrossSection:
    """A section from a DXF drawing (read with ezdxf, the ``cad`` extra): closed polylines are
    domains named by their layer, open polylines and lines are named lines (joined per layer)."""
    ezdxf = _optional("ezdxf", "cad", ".dxf")
    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as exc:
        raise SectionError(f"cannot read DXF {Path(path).name!r}: {exc}") from None
    scale, unit = _DXF_UNITS.get(int(doc.header.get("$INSUNITS", 0)), (None, None))
    if scale is None:
        raise SectionError(f"DXF {Path(path).name!r}: unsupported drawing units $INSUNITS = "
                           f"{doc.header.get('$INSUNITS')}; save the drawing in metres")
    out = _Collector(None, line_roles)
    if unit:
        out.notes.append(f"DXF drawing units are {unit}: coordinates converted to metres")
    closed: dict[str, list] = {}
    open_parts: dict[str, list] = {}
    for entity in doc.modelspace():
        kind = entity.dxftype()
        if kind == "LWPOLYLINE":
            pts = np.asarray([p[:2] for p in entity.get_points("xy")], float) * scale
            is_closed = bool(entity.closed)
            if entity.has_arc:
                out.notes.append(f"DXF layer {entity.dxf.layer!r}: arc segments replaced by "
                                 "their chords (add vertices along arcs to keep their shape)")
        elif kind == "POLYLINE":
            pts = np.asarray([(v.dxf.location.x, v.dxf.location.y) for v in entity.vertices],
                             float) * scale
            is_closed = bool(entity.is_closed)
        elif kind == "LINE":
            a, b = entity.dxf.start, entity.dxf.end
            pts = np.asarray([(a.x, a.y), (b.x, b.y)], float) * scale
            is_closed = False
        else:
            continue
        layer = entity.dxf.layer
        (closed if is_closed else open_parts).setdefault(layer, []).append(pts)
    for layer, rings in closed.items():
        if len(rings) > 1:
            raise SectionError(f"DXF layer {layer!r}: {len(rings)} closed polylines; put each "
                               "domain on its own layer (the layer name is the domain's name)")
        out.add(shapely.Polygon(rings[0]), {}, layer, "domain")
    for layer, parts in open_parts.items():
        out.add(shapely.MultiLineString(parts) if len(parts) > 1 else shapely.LineString(parts[0]),
                {}, layer, "line")
    return out.section()


# ----------------------------------------------------------------------------- the case entry
def load_section(spec: dict, base_dir: Path | str = ".", line_roles: dict | None = None) -> CrossSection:
    """A section from a case's ``section`` entry: a ``file`` (GeoJSON, WKT, GeoPackage, DXF;
    relative to ``base_dir``) with the optional ``lines_file``, ``domains_layer``,
    ``lines_layer`` and ``fields``, or inline ``{"domains": [...], "lines": [...]}``.
    ``line_roles``: the roles the case gives its lines (for files whose lines have none)."""
    if "file" not in spec:
        return CrossSection.from_mapping(spec)
    extra = set(spec) - {"file", "lines_file", "domains_layer", "lines_layer", "fields"}
    if extra:
        raise SectionError(f"a section given by 'file' takes no keys {sorted(extra)}")
    fields = spec.get("fields")
    sections = []
    for key, want in (("file", "domain" if spec.get("lines_file") else None),
                      ("lines_file", "line")):
        if not spec.get(key):
            continue
        path = Path(base_dir) / spec[key]
        if not path.exists():
            raise SectionError(f"section file {str(path)!r} not found; paths are relative to the "
                               "case file")
        suffix = path.suffix.lower()
        if suffix in (".geojson", ".json"):
            data = read_json(path)
            if isinstance(data, dict) and data.get("type") != "FeatureCollection" and \
                    key == "file" and not spec.get("lines_file"):
                sections.append(CrossSection.from_mapping(data))
                continue
            out = _Collector(fields, line_roles)
            _read_geojson(data, f"section file {path.name!r}", out, want)
            sections.append(out.section())
        elif suffix == ".wkt":
            sections.append(from_wkt_file(path))
        elif suffix == ".gpkg":
            sections.append(from_geopackage(path, spec.get("domains_layer"),
                                            spec.get("lines_layer"), fields, line_roles))
        elif suffix == ".dxf":
            sections.append(from_dxf(path, line_roles))
        else:
            raise SectionError(f"section file {path.name!r}: use .geojson, .json, .wkt, .gpkg "
                               "or .dxf")
    return CrossSection([d for s in sections for d in s.domains],
                        [ln for s in sections for ln in s.lines],
                        notes=[n for s in sections for n in s.notes])
