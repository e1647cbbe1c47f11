"""Validation problems: :class:`Problem` (path, message, fix), :class:`CaseError` listing them
all, and the translation of pydantic's errors into problems with fixes."""

from __future__ import annotations

import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from slidesim.case.model import Case
from slidesim.errors import did_you_mean as _closest


@dataclass(frozen=True)
class Problem:
    """One validation problem: where, what, and how to fix it.

    >>> print(Problem("solver.dt_s", "must be > 0.0, got 0", "give the time step in seconds"))
    solver.dt_s: must be > 0.0, got 0 (fix: give the time step in seconds)
    """

    path: str
    message: str
    fix: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message} (fix: {self.fix})"


class CaseError(ValueError):
    """A case file is invalid; ``str()`` lists every problem, one per line.

    >>> error = CaseError([Problem("solver.dt_s", "must be > 0.0, got 0", "e.g. 5e-4"),
    ...                    Problem("run", "no end", "give run.duration_s")], "slope.yaml")
    >>> print(error)
    2 problem(s) in case slope.yaml:
      - solver.dt_s: must be > 0.0, got 0 (fix: e.g. 5e-4)
      - run: no end (fix: give run.duration_s)
    >>> error.as_dicts()[1]
    {'path': 'run', 'message': 'no end', 'fix': 'give run.duration_s'}
    """

    def __init__(self, problems: list[Problem], source: str | Path | None = None):
        self.problems = list(problems)
        self.source = str(source) if source is not None else None
        head = f"{len(self.problems)} problem(s) in case"
        if self.source:
            head += f" {self.source}"
        super().__init__(head + ":\n" + "\n".join(f"  - {p}" for p in self.problems))

    def as_dicts(self) -> list[dict[str, str]]:
        return [{"path": p.path, "message": p.message, "fix": p.fix} for p in self.problems]


_FIX_HINTS = {
    "mu_s": "a friction coefficient is tan of the friction angle, ≥ 0 (e.g. 0.3 for 16.7°)",
    "mu_r": "a rolling friction coefficient is ≥ 0 (e.g. 0.1)",
    "mu_0": "a friction coefficient is ≥ 0",
    "mu_c": "a friction coefficient is ≥ 0",
    "sigma_a_n_m": "σ_a is a bond strength in N/m, ≥ 0 (0 for no cohesion)",
    "theta": "use θ between 0.5 (the thesis' value) and 1 (implicit Euler)",
    "dt_s": "give the time step in seconds, e.g. 5e-4",
    "d_min_m": "give the diameter in metres, > 0",
    "d_max_m": "give the diameter in metres, > 0",
}


_UNIT_SUFFIXES = (("_kg_m3", "kg/m³"), ("_n_m3", "N/m³"), ("_n_m", "N/m"), ("_m_s2", "m/s²"),
                  ("_m_s", "m/s"), ("_deg", "degrees"), ("_s", "seconds"), ("_m", "metres"),
                  ("_j", "J"))
"""Key suffix → unit, longest first (a key ends in its unit: dt_s, d_c_m, sigma_a_n_m)."""

_DIMENSIONLESS = frozenset({"mu_s", "mu_r", "mu_0", "mu_c", "eps_n", "eps_t", "delta_cre", "theta",
                            "kinetic_energy_ratio", "tolerance", "scale"})


def _unit_of(key: str) -> str:
    """The unit a key's suffix names ("" for a dimensionless or unitless key such as mu_s).

    >>> [_unit_of(key) for key in ("dt_s", "d_c_m", "sigma_a_n_m", "density_kg_m3", "mu_s")]
    ['seconds', 'metres', 'N/m', 'kg/m³', '']
    """
    if key in _DIMENSIONLESS:
        return ""
    return next((unit for suffix, unit in _UNIT_SUFFIXES if key.endswith(suffix)), "")


def _fmt_path(loc: tuple[Any, ...]) -> str:
    """A pydantic error location as a case-file path.

    >>> _fmt_path(("section", "domains", 0, "material"))
    'section.domains[0].material'
    >>> _fmt_path(())
    '(top level)'
    """
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _unwrap(annotation: Any) -> list[Any]:
    """The member types of an annotation (Optional/Union/list/dict peeled)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        out = []
        for arg in typing.get_args(annotation):
            out.extend(_unwrap(arg))
        return out
    return [annotation]


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that holds the last key of ``loc`` (for unknown-key suggestions)."""
    current: Any = Case
    for part in loc[:-1]:
        candidates = _unwrap(current)
        nxt = None
        for c in candidates:
            origin = typing.get_origin(c)
            if isinstance(c, type) and issubclass(c, BaseModel) and isinstance(part, str):
                if part in c.model_fields:
                    nxt = c.model_fields[part].annotation
            elif origin is dict:
                nxt = typing.get_args(c)[1]
            elif origin is list and isinstance(part, int):
                nxt = typing.get_args(c)[0]
            if nxt is not None:
                break
        if nxt is None:
            return None
        current = nxt
    for c in _unwrap(current):
        if isinstance(c, type) and issubclass(c, BaseModel):
            return c
    return None


def _problem_from_pydantic(err: dict[str, Any]) -> Problem:
    loc = tuple(err["loc"])
    path = _fmt_path(loc)
    kind = err["type"]
    key = next((p for p in reversed(loc) if isinstance(p, str)), "")
    got = err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        model = _model_at(loc)
        known = sorted(model.model_fields) if model else []
        fix = "remove it or correct the spelling"
        if known:
            fix += f"; known keys here: {', '.join(known)}{_closest(str(loc[-1]), known)}"
        return Problem(path, f"unknown key '{loc[-1]}'", fix)
    if kind == "missing" and isinstance(loc[-1], int):
        return Problem(_fmt_path(loc[:-1]), "incomplete pair: expected two numbers",
                       "write each row as [a, b], e.g. [x, y] in m or [t (s), h (m)]")
    if kind == "missing":
        return Problem(path, "required key is missing", f"add '{loc[-1]}' (see docs/case-schema.md)")
    if kind in ("greater_than_equal", "greater_than", "less_than_equal", "less_than"):
        bound = {"greater_than_equal": "≥", "greater_than": ">", "less_than_equal": "≤",
                 "less_than": "<"}[kind]
        limit = next(iter(ctx.values()), "?")
        if key == "theta":
            return Problem(path, f"θ must be in [0.5, 1], got {got}", _FIX_HINTS["theta"])
        hint = _FIX_HINTS.get(key, f"use a value {bound} {limit}")
        return Problem(path, f"must be {bound} {limit}, got {got}", hint)
    if kind == "finite_number":
        return Problem(path, f"must be a finite number, got {got}",
                       "give a number (.inf and .nan are not allowed; to leave a value out, "
                       "delete the key)")
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        integer = kind.startswith("int")
        unit = _unit_of(key)
        what = "an integer" if integer else "a number"
        fix = ("write a whole number without a decimal point" if integer else
               "write a plain number") + (f" in {unit} (SI; no unit text)" if unit else "")
        if isinstance(got, bool):
            fix += "; true/false are not numbers"
        return Problem(path, f"expected {what}, got {got!r}", fix)
    if kind in ("bool_type", "bool_parsing"):
        return Problem(path, f"expected true or false, got {got!r}", "write true or false")
    shapes = {"tuple_type": ("a pair [a, b]", "write [x, y] in m, or [t (s), h (m)]"),
              "list_type": ("a list [...]", "write a YAML list, e.g. [[0, 0], [10, 0], [10, 5]]"),
              "dict_type": ("a mapping {key: value}", "write the keys of this section as "
                            "key: value (see docs/case-schema.md)"),
              "model_type": ("a mapping {key: value}", "write the keys of this section as "
                             "key: value (see docs/case-schema.md)"),
              "string_type": ("a text value", "write a name or text (quote it if it looks "
                              "like a number)")}
    if kind in shapes:
        what, fix = shapes[kind]
        return Problem(path, f"expected {what}, got {got!r}"[:200], fix)
    if kind in ("too_long", "too_short"):
        if loc and isinstance(got, (list, tuple)) and kind == "too_long" and len(got) > 2 and \
                all(not isinstance(v, (list, dict)) for v in got):
            return Problem(path, f"expected a pair [a, b], got {len(got)} values",
                           "write each row as [a, b]")
        limit = ctx.get("min_length" if kind == "too_short" else "max_length", "?")
        return Problem(path, f"has {ctx.get('actual_length', '?')} item(s); "
                       f"{'at least' if kind == 'too_short' else 'at most'} {limit} needed",
                       "see docs/case-schema.md for this key")
    if kind == "literal_error":
        return Problem(path, f"invalid value {got!r}", f"use one of {ctx.get('expected', '?')}")
    return Problem(path, err["msg"], "see docs/case-schema.md for this key")
