"""Cross-checks of materials, names, pairs, solver and run: what needs more than one field."""

from __future__ import annotations

import math
import re

from slidesim.case.model import Case
from slidesim.case.problems import Problem, _closest
from slidesim.case.settings import DT_SAFETY
from slidesim.loads.base import GRAVITY_M_S2


def _check_materials(case: Case, problems: list[Problem]) -> None:
    for name, mat in case.materials.items():
        g = mat.grains
        base = f"materials.{name}.grains"
        if g.d_min_m >= g.d_max_m:
            problems.append(Problem(f"{base}.d_min_m",
                                    f"d_min_m ({g.d_min_m:g} m) must be smaller than d_max_m "
                                    f"({g.d_max_m:g} m)",
                                    "give d_min_m < d_max_m (swap them if inverted)"))
        if g.law == "sieve" and not g.sieve:
            problems.append(Problem(f"{base}.sieve", "law: sieve needs a sieve table",
                                    "add sieve: [[d_m, fraction_passing], ...] or use law: "
                                    "uniform_volume"))
        if g.law != "sieve" and g.sieve:
            problems.append(Problem(f"{base}.sieve", f"a sieve table is given with law: {g.law}",
                                    "set law: sieve, or remove the table"))
        if g.law == "sieve" and g.sieve:
            ds = [row[0] for row in g.sieve]
            fs = [row[1] for row in g.sieve]
            if any(b <= a for a, b in zip(ds, ds[1:])) or any(b < a for a, b in zip(fs, fs[1:])):
                problems.append(Problem(f"{base}.sieve", "diameters must increase and fractions "
                                        "must not decrease", "sort the table by diameter"))
            if not (math.isclose(ds[0], g.d_min_m) and math.isclose(ds[-1], g.d_max_m)
                    and fs[0] == 0 and math.isclose(fs[-1], 1.0)):
                problems.append(Problem(f"{base}.sieve",
                                        "the table must run from [d_min_m, 0] to [d_max_m, 1]",
                                        "start at d_min_m with 0 and end at d_max_m with 1"))


def _known_names_text(case: Case) -> str:
    return (f"known domains: {', '.join(case._domain_materials) or '(none)'}; "
            f"known lines: {', '.join(case._line_roles) or '(none)'}")


NAME_PATTERN = re.compile(r"^\w[\w.+-]*$")
"""Names of domains, lines and materials: they become HDF5 group names, VTK field names and
parts of file names, so a letter, digit or _ first, then those and . + - (no /, spaces, or
control characters)."""


def _check_name_text(case: Case, problems: list[Problem]) -> None:
    where = [(f"materials.{m}", m, "material") for m in case.materials]
    sec = case.section
    for i, dom in enumerate(sec.domains or []):
        where.append((f"section.domains[{i}].name", dom.name, "domain"))
    for i, line in enumerate(sec.lines or []):
        where.append((f"section.lines[{i}].name", line.name, "line"))
    if sec.file is not None:
        where += [("section.file", n, "domain") for n in case._domain_materials]
        where += [("section.file", n, "line") for n in case._line_roles]
    for path, name, kind in where:
        if len(name) > 64 or not NAME_PATTERN.match(name):
            problems.append(Problem(path, f"{kind} name {name!r} cannot be used: names become "
                                    "HDF5 groups and file names",
                                    "use at most 64 letters, digits and _ . + - , starting with "
                                    "a letter, digit or _ (e.g. " +
                                    repr(re.sub(r"[^\w.+-]", "_", name).lstrip(".+-")[:64] or "L1")
                                    + ")"))


def _check_names(case: Case, problems: list[Problem]) -> None:
    _check_name_text(case, problems)
    domains = case._domain_materials
    lines = case._line_roles
    everything = list(domains) + list(lines)
    for name, spec in case.lines.items():
        path = f"lines.{name}"
        if name not in lines:
            problems.append(Problem(path, f"unknown name '{name}' in lines; known lines: "
                                    f"{', '.join(lines) or '(none)'}",
                                    f"use a line of the section{_closest(name, list(lines))}"))
            continue
        if spec.role is not None and spec.role != lines[name]:
            problems.append(Problem(f"{path}.role", f"role '{spec.role}' differs from the "
                                    f"section's role '{lines[name]}'",
                                    "remove the role here or make both agree"))
        sw = spec.slip_weakening
        if sw is not None:
            mu_0 = spec.mu_s if sw.mu_0 is None else sw.mu_0
            if sw.mu_c > mu_0:
                problems.append(Problem(f"{path}.slip_weakening.mu_c",
                                        f"mu_c ({sw.mu_c:g}) exceeds mu_0 ({mu_0:g}): that is "
                                        "strengthening", "give mu_c ≤ mu_0"))
    seen_pairs: dict[frozenset[str], int] = {}
    for i, inter in enumerate(case.interactions):
        path = f"interactions[{i}].between"
        bad = False
        for name in inter.between:
            if name not in domains and name not in lines:
                problems.append(Problem(path, f"unknown name '{name}' in {path}; "
                                        f"{_known_names_text(case)}",
                                        f"use a domain or line name{_closest(name, everything)}"))
                bad = True
        if bad:
            continue
        a, b = inter.between
        if a in lines and b in lines:
            problems.append(Problem(path, f"'{a}' and '{b}' are both lines; lines do not touch "
                                    "each other", "pair a line with a domain, or two domains"))
        if a in lines and a == b:
            continue
        pair = frozenset(inter.between)
        if pair in seen_pairs:
            problems.append(Problem(path, f"the pair {a}–{b} is already set in "
                                    f"interactions[{seen_pairs[pair]}]", "merge the two entries"))
        seen_pairs.setdefault(pair, i)
        if inter.mu_s is None and inter.mu_r is None and inter.sigma_a_n_m is None:
            problems.append(Problem(f"interactions[{i}]", "no parameter to override",
                                    "give mu_s, mu_r and/or sigma_a_n_m, or remove the entry"))


def max_time_step(case: Case) -> tuple[float, float, str]:
    """(dt_max in s, r_min in m, material) of the Δt criterion dt ≤ 0.05·sqrt(r_min/g)."""
    name, mat = min(case.materials.items(), key=lambda kv: kv[1].grains.d_min_m)
    r_min = 0.5 * mat.grains.d_min_m
    return DT_SAFETY * math.sqrt(r_min / GRAVITY_M_S2), r_min, name


def _check_solver_run(case: Case, problems: list[Problem]) -> None:
    dt_max, r_min, name = max_time_step(case)
    dt = case.solver.dt_s
    if dt > dt_max:
        problems.append(Problem(
            "solver.dt_s",
            f"Δt = {dt:g} s is too large for the smallest radius r_min = {r_min:g} m (material "
            f"'{name}'): over one step g·Δt² and g·Δt must stay small versus r_min, so "
            f"Δt ≤ 0.05·sqrt(r_min/g) = {dt_max:.3g} s",
            f"set solver.dt_s ≤ {dt_max:.3g}",
        ))
    adaptive = case.solver.adaptive
    if adaptive is not None and not dt <= adaptive.dt_max_s <= dt_max:
        problems.append(Problem(
            "solver.adaptive.dt_max_s",
            f"{adaptive.dt_max_s:g} s must lie between solver.dt_s ({dt:g} s) and the "
            f"stability bound 0.05·sqrt(r_min/g) = {dt_max:.3g} s (r_min = {r_min:g} m)",
            f"set dt_max_s between {dt:g} and {dt_max:.3g}",
        ))
    if case.solver.method == "mprgp" and case.solver.convergence != "max_velocity_change":
        problems.append(Problem(
            "solver.method",
            "mprgp stops on the largest contact-law violation in m/s, not on "
            f"{case.solver.convergence}",
            "set solver.convergence: max_velocity_change (tolerance in m/s) or use "
            "method gauss_seidel",
        ))
    if case.solver.method == "mprgp" and case.solver.acceleration != "none":
        problems.append(Problem(
            "solver.acceleration",
            "anderson accelerates the Gauss–Seidel sweeps; mprgp is a conjugate gradient "
            "already",
            "set solver.acceleration: none, or a Gauss–Seidel method (gauss_seidel, coloured_gauss_seidel, domain_gauss_seidel)",
        ))
    if case.solver.min_sweeps > case.solver.max_sweeps:
        problems.append(Problem(
            "solver.min_sweeps",
            f"min_sweeps = {case.solver.min_sweeps} exceeds max_sweeps = "
            f"{case.solver.max_sweeps}",
            f"set solver.min_sweeps ≤ {case.solver.max_sweeps} or raise solver.max_sweeps",
        ))
    relax_dt = case.run.preparation.relaxation.dt_s
    if relax_dt is not None and relax_dt > dt_max:
        problems.append(Problem(
            "run.preparation.relaxation.dt_s",
            f"Δt = {relax_dt:g} s is too large for the smallest radius r_min = {r_min:g} m: "
            f"Δt ≤ 0.05·sqrt(r_min/g) = {dt_max:.3g} s",
            f"set run.preparation.relaxation.dt_s ≤ {dt_max:.3g}",
        ))
    cement = case.run.preparation.relaxation.cement_lines_at_rest
    for i, name in enumerate(cement or []):
        if name not in case.lines:
            problems.append(Problem(
                f"run.preparation.relaxation.cement_lines_at_rest[{i}]",
                f"unknown line '{name}'; lines with a strength: {', '.join(case.lines) or '(none)'}",
                f"use a name of the lines section{_closest(name, list(case.lines))}"))
        elif not case.lines[name].sigma_a_n_m > 0:
            problems.append(Problem(
                f"run.preparation.relaxation.cement_lines_at_rest[{i}]",
                f"line '{name}' has sigma_a_n_m = 0: it has no cohesion to form",
                f"remove '{name}' or give lines.{name}.sigma_a_n_m > 0"))
    if cement is not None and case.run.preparation.relaxation.method != "creep":
        problems.append(Problem("run.preparation.relaxation.cement_lines_at_rest",
                                "only used by method: creep",
                                "set method: creep or remove cement_lines_at_rest"))
    run = case.run
    if run.duration_s is None and run.stop is None:
        problems.append(Problem("run", "no end: neither duration_s nor stop",
                                "add duration_s: SECONDS and/or stop: {kinetic_energy_j: ...}"))
    if run.stop is not None and run.stop.kinetic_energy_j is None and run.stop.max_velocity_m_s is None:
        problems.append(Problem("run.stop", "no criterion", "give kinetic_energy_j and/or "
                                "max_velocity_m_s"))
    if run.duration_s is not None and run.output_interval_s > run.duration_s:
        problems.append(Problem("run.output_interval_s", f"{run.output_interval_s:g} s is longer "
                                f"than the run ({run.duration_s:g} s)",
                                "use an output interval shorter than duration_s"))
