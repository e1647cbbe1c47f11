"""The specs of the triggers under `triggers:` (water table, seismic, erosion).

Each spec is one field of :class:`TriggersSpec`; the trigger itself (its load, installation and
end time) is registered in :data:`slidesim.loads.triggers.TRIGGERS` under the same name."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from slidesim.case.base import Point, _Strict
from slidesim.strict_types import Number


class WaterTableSpec(_Strict):
    """A rising water table (SPEC §6, thesis 5.2.3, 5.3.4)."""

    line: str | None = Field(
        default=None,
        description="Reference line the table is measured from; null: the line with role "
        "rupture_surface.",
    )
    dip_deg: Number | None = Field(
        default=None,
        ge=-90,
        le=90,
        description="Dip of a straight table (degrees, positive when it descends towards +x); "
        "at height 0 it passes through the lower end of the reference line and the height is "
        "measured normal to it; null (and no polyline): parallel to the reference line "
        "(bedding), F_p = V·γ_w·cos θ normal to it.",
    )
    polyline: list[Point] | None = Field(
        default=None,
        description="Trace of the table at height 0, [[x, y], ...] in m; the height raises it "
        "vertically. Instead of dip_deg.",
    )
    rise_rate_m_s: Number | None = Field(
        default=None, gt=0, description="Constant rise rate of the table (m/s), from height 0."
    )
    schedule: list[tuple[Number, Number]] | None = Field(
        default=None,
        description="Height history [[t (s), h (m)], ...], t from the trigger start, "
        "increasing; linear in between. Instead of rise_rate_m_s.",
    )
    final_height_m: Number | None = Field(
        default=None,
        ge=0,
        description="Height where the rise stops (m); required with rise_rate_m_s; null with "
        "a schedule: its last height.",
    )
    start_s: Number = Field(
        default=0.0, ge=0, description="Delay after the relaxed state before the rise starts (s)."
    )
    d_c_m: Number = Field(
        default=5.0,
        gt=0,
        description="Displacement after which a disk's buoyancy is switched off (m): "
        "dynamic, dilatant flow is treated as dry.",
    )
    gamma_w_n_m3: Number = Field(
        default=9810.0, gt=0, description="Unit weight of water γ_w (N/m³)."
    )
    buoyancy: Literal["centre", "area"] = Field(
        default="centre",
        description="How much of a disk carries pore pressure: centre: the whole disk "
        "(V = π r²) once its centre is below the table; area: the part of the disk below the "
        "table (the circular segment it cuts), so the force grows continuously as the table "
        "crosses the disk (docs/loads.md).",
    )

    # what the fields mean together, read here once by the trigger, its load and the
    # limit-equilibrium estimate
    def reference_line(self, line_roles: dict[str, str]) -> str | None:
        """The line the table is measured from: ``line``, else the first of ``line_roles``
        (name → role, in section order) with role rupture_surface; None when there is none
        (the trigger's check reports it)."""
        if self.line is not None:
            return self.line
        return next((name for name, role in line_roles.items() if role == "rupture_surface"),
                    None)

    @property
    def form(self) -> Literal["polyline", "dip", "parallel"]:
        """The table's shape: "polyline" (``polyline`` raised vertically), "dip" (straight,
        dipping ``dip_deg``) or "parallel" (parallel to the reference line, the bedding)."""
        if self.polyline is not None:
            return "polyline"
        return "dip" if self.dip_deg is not None else "parallel"

    @property
    def end_height_m(self) -> float | None:
        """Height where the rise stops (m): ``final_height_m``, else the schedule's last
        height (None: neither given, which the trigger's check reports)."""
        if self.final_height_m is None and self.schedule:
            return self.schedule[-1][1]
        return self.final_height_m


class SeismicSpec(_Strict):
    """A base acceleration applied to the box."""

    accelerogram: str = Field(
        description="CSV file (relative to the case file) with columns t (s), a_x (m/s²), "
        "a_y (m/s²)."
    )
    scale: Number = Field(default=1.0, description="Factor applied to the accelerations (dimensionless).")
    start_s: Number = Field(
        default=0.0, ge=0, description="Delay after the relaxed state before t = 0 of the record (s)."
    )


class ErosionSpec(_Strict):
    """Erosion: disks inside a window moving along a line are removed."""

    line: str = Field(description="Name of the line the window moves along.")
    window_m: Number = Field(gt=0, description="Length of the window along the line (m).")
    speed_m_s: Number = Field(gt=0, description="Speed of the window along the line (m/s).")
    start_m: Number = Field(
        default=0.0, ge=0, description="Start of the window, arc length from the line's first point (m)."
    )


class TriggersSpec(_Strict):
    """Triggers applied after the relaxed state; any combination, or none."""

    water_table: WaterTableSpec | None = Field(default=None, description="Rising water table.")
    seismic: SeismicSpec | None = Field(default=None, description="Seismic accelerogram.")
    erosion: ErosionSpec | None = Field(default=None, description="Erosion window.")
