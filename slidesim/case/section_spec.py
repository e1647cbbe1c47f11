"""The `section` of a case: a section file, or inline domains and named lines."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from slidesim.case.base import LineRole, Point, _Strict


class DomainSpec(_Strict):
    """One granular domain (a layer or formation) of an inline section."""

    name: str = Field(description="Domain name, unique in the section; used by `interactions`.")
    material: str = Field(description="Key of the domain's material in `materials`.")
    polygon: list[Point] = Field(
        min_length=3,
        description="Outline [[x, y], ...] in m (x along the slide direction, y up); "
        "closed implicitly (the last point joins the first).",
    )


class SectionLineSpec(_Strict):
    """One named line (a boundary of the box) of an inline section."""

    name: str = Field(description="Line name, unique in the section (e.g. SR, BF, SS).")
    role: LineRole = Field(
        description="rupture_surface (SR), buttress (BF), separation_surface (SS) or wall "
        "(a container wall with no strength role, e.g. the head scarp HS)."
    )
    points: list[Point] = Field(
        min_length=2, description="Polyline [[x, y], ...] in m; each pair of points is a segment."
    )


class SectionSpec(_Strict):
    """The cross-section: either `file`, or inline `domains` and `lines`."""

    file: str | None = Field(
        default=None,
        description="Section file relative to the case file: GeoJSON (.geojson, .json), WKT "
        "(.wkt), GeoPackage (.gpkg, extra `gis`) or DXF (.dxf, extra `cad`); coordinates in "
        "projected metres (x along the slide direction, y up). docs/sections.md: from QGIS.",
    )
    lines_file: str | None = Field(
        default=None,
        description="A second file holding the lines, when `file` holds only the domains.",
    )
    domains_layer: str | None = Field(
        default=None, description="GeoPackage: the layer of the domain polygons (default: "
        "every layer's polygons).",
    )
    lines_layer: str | None = Field(
        default=None, description="GeoPackage: the layer of the lines (default: every "
        "layer's lines).",
    )
    fields: dict[Literal["name", "material", "role", "kind"], str] | None = Field(
        default=None,
        description="Attribute names of the file's features when not name, material, role "
        "(e.g. {name: layer_id, material: unit}).",
    )
    domains: list[DomainSpec] | None = Field(
        default=None, description="Inline domains (instead of `file`)."
    )
    lines: list[SectionLineSpec] | None = Field(
        default=None, description="Inline named lines (instead of `file`)."
    )
