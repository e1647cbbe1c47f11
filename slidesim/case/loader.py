"""Loading a case: read and parse the file, validate the models, then :func:`_cross_check`
(what needs the whole case, the section's geometry loaded on the way). Every problem is raised at
once as a :class:`CaseError`; a valid case comes back as a :class:`LoadedCase`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from slidesim.case.check_fields import _check_materials, _check_names, _check_solver_run
from slidesim.case.check_section import _check_section
from slidesim.case.check_triggers import _check_triggers
from slidesim.case.loaded import LoadedCase
from slidesim.case.model import Case
from slidesim.case.problems import CaseError, Problem, _problem_from_pydantic
from slidesim.yaml_input import YamlInputError, load_yaml

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.scene.crosssection import CrossSection


def load_case(path: str | Path) -> LoadedCase:
    """Read, parse (:func:`slidesim.yaml_input.load_yaml`: safe, duplicate keys refused) and
    validate a case file: the case and its cross-section (:class:`LoadedCase`); raise
    :class:`CaseError`."""
    path = Path(path).expanduser()
    if path.is_dir():
        raise CaseError([Problem("CASE", f"{path} is a folder", "give the case file (.yaml) "
                                 "inside it")], path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CaseError(
            [Problem("CASE", f"cannot read {path}: {exc.strerror or exc}", "give an existing case file")],
            path,
        ) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CaseError([Problem("(file)", f"not UTF-8 text (byte {exc.start} is "
                                 f"0x{raw[exc.start]:02x})",
                                 "save the case file as UTF-8 (a text editor's encoding menu)")],
                        path) from None
    try:
        data = load_yaml(text)
    except YamlInputError as exc:
        where = f" at line {exc.line}, column {exc.column}" if exc.line is not None else ""
        raise CaseError(
            [Problem("(file)", f"YAML syntax error{where}: {exc.reason}",
                     "correct the YAML (indentation, colons, brackets; each key once)")],
            path,
        ) from None
    return parse_case(data, base_dir=path.resolve().parent, source_text=text, source_path=path)


def parse_case(
    data: Any,
    base_dir: str | Path = ".",
    source_text: str = "",
    source_path: str | Path | None = None,
) -> LoadedCase:
    """Validate already-parsed case data (a dict): the case and its cross-section
    (:class:`LoadedCase`); raise :class:`CaseError`.

    Every problem is reported at once, each with its path and its fix:

    >>> try:
    ...     parse_case({"sectoin": {}, "solver": {"dt_s": 0}})
    ... except CaseError as err:
    ...     for problem in err.problems:
    ...         print(problem.path, "|", problem.fix)  # doctest: +NORMALIZE_WHITESPACE
    section | add 'section' (see docs/case-schema.md)
    materials | add 'materials' (see docs/case-schema.md)
    solver.dt_s | give the time step in seconds, e.g. 5e-4
    sectoin | remove it or correct the spelling; known keys here: description, interactions,
    lines, materials, run, section, solver, triggers; did you mean 'section'?
    """
    if not isinstance(data, dict):
        raise CaseError(
            [Problem("(top level)", f"expected a mapping of sections, got {type(data).__name__}",
                     "start the file with keys such as section:, materials:, run:")],
            source_path,
        )
    try:
        case = Case.model_validate(data)
    except ValidationError as exc:
        problems = [_problem_from_pydantic(e) for e in exc.errors()]
        raise CaseError(problems, source_path) from None
    case._source_text = source_text
    case._source_path = Path(source_path).resolve() if source_path is not None else None
    case._base_dir = Path(base_dir).resolve()
    problems, section, size = _cross_check(case)
    if problems:
        raise CaseError(problems, source_path)
    return LoadedCase(case, section, size)

def _cross_check(case: Case) -> tuple[list[Problem], CrossSection | None, Any]:
    """The problems found across the case, its cross-section (None where it failed) and the
    scene's :class:`~slidesim.scene.size_estimate.SizeEstimate` (None where not reached)."""
    problems: list[Problem] = []
    _check_materials(case, problems)
    _check_solver_run(case, problems)
    section = _check_section(case, problems)
    if case._line_roles or case._domain_materials:  # names known (else the section failed)
        _check_names(case, problems)
        _check_triggers(case, section, problems)
    size = None
    if not problems and section is not None:
        from slidesim.scene.size_estimate import estimate, size_problem

        size = estimate(case, section)
        too_big = size_problem(case, size)
        if too_big:
            problems.append(Problem(*too_big))
    return problems, section, size
