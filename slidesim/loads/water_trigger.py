"""The water-table trigger (case key ``triggers.water_table``): its case checks, its installation
as a :class:`~slidesim.loads.water_table.WaterTable` load, the mask it adds to the outputs and the
time its rise ends. The load itself, its geometry and the line resultants are
:mod:`slidesim.loads.water_table`; the height schedules :mod:`slidesim.loads.water_schedule`.
"""

from __future__ import annotations

import math

from slidesim.errors import did_you_mean
from slidesim.loads.base import OutputMask, Trigger
from slidesim.loads.water_table import WaterTable


class WaterTableTrigger(Trigger):
    """``triggers.water_table``: a :class:`WaterTable` load, whose level and submerged mask the
    run's outputs record; finished when the rise stops."""

    name = "water_table"
    masks = (OutputMask(
        "submerged",
        frames="1 where the disk is below the water table (its centre; with buoyancy: area, any "
               "part of it) and still carries buoyancy (displacement below the water table's "
               "D_c).",
        series="Disks carrying buoyancy (with buoyancy: area, the partly submerged ones "
               "included)."),)

    def check(self, case, section, spec):
        """The reference line (named, or the rupture surface), one form of the table, one rise."""
        wt, base, lines = spec, "triggers.water_table", case.line_roles
        problems = []
        if wt.line is not None:
            if wt.line not in lines:
                problems.append((f"{base}.line", f"unknown name '{wt.line}' in {base}.line; "
                                 f"known lines: {', '.join(lines) or '(none)'}",
                                 f"use a line of the section{did_you_mean(wt.line, list(lines))}"))
        elif wt.reference_line(lines) is None:
            problems.append((base, "a water table needs a line with role rupture_surface "
                             f"(lines: {', '.join(f'{k} ({v})' for k, v in lines.items())})",
                             "give the sliding surface role: rupture_surface in the section, or "
                             "name the reference line in triggers.water_table.line"))
        if wt.dip_deg is not None and wt.polyline is not None:
            problems.append((base, "both dip_deg and polyline are given",
                             "keep one of them (neither: parallel to the bedding)"))
        if wt.polyline is not None and len(wt.polyline) < 2:
            problems.append((f"{base}.polyline", "needs at least 2 points",
                             "give [[x, y], [x, y], ...] in metres"))
        if (wt.rise_rate_m_s is None) == (wt.schedule is None):
            problems.append((base, "give exactly one of rise_rate_m_s and schedule",
                             "e.g. rise_rate_m_s: 0.25 with final_height_m: 40"))
        if wt.rise_rate_m_s is not None and wt.final_height_m is None:
            problems.append((f"{base}.final_height_m", "required with rise_rate_m_s",
                             "add final_height_m: the height where the rise stops (m)"))
        if wt.schedule is not None:
            ts = [row[0] for row in wt.schedule]
            hs = [row[1] for row in wt.schedule]
            if not wt.schedule:
                problems.append((f"{base}.schedule", "empty", "give [[t, h], ...]"))
            elif any(b <= a for a, b in zip(ts, ts[1:])) or ts[0] < 0:
                problems.append((f"{base}.schedule", "times must start at ≥ 0 s and increase",
                                 "sort the rows by time"))
            elif any(h < 0 for h in hs):
                problems.append((f"{base}.schedule", "heights must be ≥ 0 m",
                                 "give heights in metres above the reference line"))
            elif wt.final_height_m is not None and not math.isclose(wt.final_height_m, hs[-1]):
                problems.append((f"{base}.final_height_m",
                                 f"{wt.final_height_m:g} m differs from the schedule's last "
                                 f"height {hs[-1]:g} m", "remove final_height_m"))
        return problems

    def install(self, case, section, spec, sim, start_time, installed):
        water = WaterTable.from_case(case, section, start_time=start_time)
        installed.water = water
        sim.add_load(water)
        return water

    def output_masks(self, installed, sim):
        # "submerged" in the outputs: below the table *and* carrying buoyancy (not switched
        # off past D_c), as the output registry says
        return {"submerged": installed.active(sim)}

    def end_time(self, case, section, spec):
        if spec.schedule:
            return spec.start_s + spec.schedule[-1][0]
        return spec.start_s + spec.final_height_m / spec.rise_rate_m_s
