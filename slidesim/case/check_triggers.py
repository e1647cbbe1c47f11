"""Cross-checks of `triggers`: the lines a trigger needs, the water table's form, the
accelerogram read by the run's parser, the reach of the erosion window."""

from __future__ import annotations

import math

from slidesim.case.model import Case
from slidesim.case.problems import Problem, _closest


def _check_triggers(case: Case, problems: list[Problem]) -> None:
    lines = case._line_roles
    wt = case.triggers.water_table
    if wt is not None:
        base = "triggers.water_table"
        if wt.line is not None:
            if wt.line not in lines:
                problems.append(Problem(f"{base}.line", f"unknown name '{wt.line}' in {base}.line; "
                                        f"known lines: {', '.join(lines) or '(none)'}",
                                        f"use a line of the section{_closest(wt.line, list(lines))}"))
        elif "rupture_surface" not in lines.values():
            problems.append(Problem(base, "a water table needs a line with role rupture_surface "
                                    f"(lines: {', '.join(f'{k} ({v})' for k, v in lines.items())})",
                                    "give the sliding surface role: rupture_surface in the "
                                    "section, or name the reference line in "
                                    "triggers.water_table.line"))
        if wt.dip_deg is not None and wt.polyline is not None:
            problems.append(Problem(base, "both dip_deg and polyline are given",
                                    "keep one of them (neither: parallel to the bedding)"))
        if wt.polyline is not None and len(wt.polyline) < 2:
            problems.append(Problem(f"{base}.polyline", "needs at least 2 points",
                                    "give [[x, y], [x, y], ...] in metres"))
        if (wt.rise_rate_m_s is None) == (wt.schedule is None):
            problems.append(Problem(base, "give exactly one of rise_rate_m_s and schedule",
                                    "e.g. rise_rate_m_s: 0.25 with final_height_m: 40"))
        if wt.rise_rate_m_s is not None and wt.final_height_m is None:
            problems.append(Problem(f"{base}.final_height_m", "required with rise_rate_m_s",
                                    "add final_height_m: the height where the rise stops (m)"))
        if wt.schedule is not None:
            ts = [row[0] for row in wt.schedule]
            hs = [row[1] for row in wt.schedule]
            if not wt.schedule:
                problems.append(Problem(f"{base}.schedule", "empty", "give [[t, h], ...]"))
            elif any(b <= a for a, b in zip(ts, ts[1:])) or ts[0] < 0:
                problems.append(Problem(f"{base}.schedule", "times must start at ≥ 0 s and "
                                        "increase", "sort the rows by time"))
            elif any(h < 0 for h in hs):
                problems.append(Problem(f"{base}.schedule", "heights must be ≥ 0 m",
                                        "give heights in metres above the reference line"))
            elif wt.final_height_m is not None and not math.isclose(wt.final_height_m, hs[-1]):
                problems.append(Problem(f"{base}.final_height_m",
                                        f"{wt.final_height_m:g} m differs from the schedule's last "
                                        f"height {hs[-1]:g} m", "remove final_height_m"))
    sm = case.triggers.seismic
    if sm is not None:
        path = case.path_of(sm.accelerogram)
        if not path.is_file():
            problems.append(Problem("triggers.seismic.accelerogram", f"file not found: {path}",
                                    "give a CSV (t, a_x, a_y) relative to the case file"))
        else:
            from slidesim.errors import InputError
            from slidesim.loads.seismic import read_accelerogram

            try:  # the parser the run uses, so that what check accepts, run reads
                read_accelerogram(path)
            except InputError as exc:
                problems.append(Problem("triggers.seismic.accelerogram", str(exc),
                                        "give rows of three numbers t (s), a_x, a_y (m/s²), "
                                        "times increasing; separators , ; or blanks"))
    er = case.triggers.erosion
    if er is not None and er.line not in lines:
        problems.append(Problem("triggers.erosion.line", f"unknown name '{er.line}' in "
                                f"triggers.erosion.line; known lines: {', '.join(lines) or '(none)'}",
                                f"use a line of the section{_closest(er.line, list(lines))}"))
    elif er is not None and case._cross_section is not None:
        _check_erosion_reach(case, problems)


def _check_erosion_reach(case: Case, problems: list[Problem]) -> None:
    """The erosion window must sweep some granular domain, or it would remove nothing."""
    import shapely
    from shapely import ops

    er = case.triggers.erosion
    line = shapely.LineString(case._cross_section.line(er.line).points)
    if er.start_m >= line.length:
        problems.append(Problem("triggers.erosion.start_m", f"{er.start_m:g} m is beyond the end "
                                f"of line '{er.line}' ({line.length:.6g} m long): the window "
                                "would remove nothing", f"give start_m < {line.length:.6g} m"))
        return
    from slidesim.loads.erosion import case_thickness

    thickness = case_thickness(case)  # the band the run's window erodes
    swept = shapely.buffer(ops.substring(line, er.start_m, line.length), thickness,
                           single_sided=True)
    domains = shapely.union_all([d.polygon for d in case._cross_section.domains])
    if shapely.intersection(swept, domains).area <= 1e-3 * thickness**2:  # slivers along an edge
        problems.append(Problem("triggers.erosion", f"the window along '{er.line}' from "
                                f"{er.start_m:g} m sweeps no domain (it removes disks within "
                                f"{thickness:g} m on the line's left side): it would remove "
                                "nothing", "choose a line the domains rest on, or a start_m "
                                "before the grains"))
