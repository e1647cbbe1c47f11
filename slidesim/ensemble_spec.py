"""What an ensemble is: the ``--vary`` values and seeds of ``slidesim ensemble``, its members
and their case files, every one checked before any work starts.

An ensemble of a case is the Cartesian product of the values of each ``--vary KEY=V1,V2,...``
(the first key varies slowest) times ``--seeds N`` seeds. ``KEY`` is a dotted case key
(``solver.dt_s``, ``materials.rock.grains.d_min_m``, ``interactions.0.mu_s``): each part is a
key of the case schema, a name the case defines (a material; a line, also one of the section
that ``lines`` leaves out, checked when the member is validated) or a list index. Values are
read like case-file values (YAML: ``5e-3`` is a number, ``[1, 2]`` a list; commas inside
brackets do not split).

Seed ``k`` (0 ≤ k < N) sets ``run.seed`` to the member's ``run.seed + k`` and the deposition
seed ``run.preparation.deposition.seed`` to its own base ``+ k`` — the case's deposition seed
where the case sets one and ``run.seed`` is not varied, the member's ``run.seed`` otherwise —
so seed 0 of an unvaried case is the case itself.

Each member's case is the case file's data with its values set, paths made absolute (the
member's case file lives in ``DIR/members/<id>/``), validated by :func:`slidesim.case.parse_case`;
the problems of every bad member are reported together, each naming the member and the key.
"""

from __future__ import annotations

import copy
import itertools
import json
import types
import typing
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from slidesim.errors import InputError
from slidesim.errors import did_you_mean as _closest

FORMAT = "slidesim-ensemble"
VERSION = 1
SEED_KEY = "run.seed"
DEPOSITION_SEED_KEY = "run.preparation.deposition.seed"
PATH_KEYS = ("section.file", "section.lines_file", "triggers.seismic.accelerogram")
"""Case keys holding a path relative to the case file."""


@dataclass(frozen=True)
class Variation:
    """One ``--vary KEY=V1,V2,...``: the dotted key and its values (as a case file reads them)."""

    key: str
    values: tuple


@dataclass(frozen=True)
class Member:
    """One case of the ensemble: its id (the folder name), the combination of varied values
    (index and values by key) and its seeds."""

    id: str
    combination: int
    values: dict
    seed: int
    deposition_seed: int

    def label(self) -> str:
        """``solver.dt_s = 0.004, seed 3`` (for messages)."""
        parts = [f"{k} = {value_text(v)}" for k, v in self.values.items()]
        return ", ".join(parts + [f"seed {self.seed}"])


def value_text(value: Any) -> str:
    """A value as written on the command line (text as is, anything else as JSON)."""
    return value if isinstance(value, str) else json.dumps(value)


# ------------------------------------------------------------------------------- --vary
def _split_values(text: str) -> list[str]:
    """Split at the commas outside brackets and braces."""
    parts, depth, current = [], 0, ""
    for char in text:
        if char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        if char == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += char
    return parts + [current]


def parse_vary(text: str) -> Variation:
    """``KEY=V1,V2,...`` → :class:`Variation`; :class:`InputError` names what is wrong."""
    from slidesim.yaml_input import YamlInputError, load_yaml

    key, sep, values_text = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError(f"--vary {text!r}: write KEY=V1,V2,... (e.g. --vary solver.dt_s=5e-3,2.5e-3)")
    if not values_text.strip():
        raise InputError(f"--vary {key}: no values after '=' (give one or more, separated by commas)")
    values = []
    for piece in _split_values(values_text):
        if not piece.strip():
            raise InputError(f"--vary {key}: an empty value in {values_text!r} (remove the "
                             "extra comma)")
        try:
            values.append(load_yaml(piece.strip()))
        except YamlInputError as exc:
            raise InputError(f"--vary {key}: cannot read the value {piece.strip()!r} "
                             f"({exc.reason})") from None
    canonical = [json.dumps(v, sort_keys=True) for v in values]
    if len(set(canonical)) != len(canonical):
        raise InputError(f"--vary {key}: a value is given twice in {values_text!r}")
    return Variation(key, tuple(values))


# -------------------------------------------------------------------------- keys and values
def _candidates(annotation: Any) -> list[Any]:
    """The member types of an annotation (Annotated, Optional and unions peeled)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _candidates(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return [c for arg in typing.get_args(annotation) for c in _candidates(arg)]
    return [annotation]


def _all_defaults(annotation: Any) -> bool:
    """Whether ``annotation`` is a model whose keys all have defaults (``{}`` is valid)."""
    return any(isinstance(c, type) and issubclass(c, BaseModel)
               and not any(f.is_required() for f in c.model_fields.values())
               for c in _candidates(annotation))


def check_key(data: dict, key: str) -> None:
    """Raise :class:`InputError` unless ``key`` addresses a key of the case schema in ``data``
    (the case file's data): the unknown part is named with the keys known there."""
    from slidesim.case import Case

    parts = key.split(".")
    if any(not p for p in parts):
        raise InputError(f"--vary {key}: an empty part in the dotted key (write e.g. solver.dt_s)")
    annotation: Any = Case
    node: Any = data
    for i, part in enumerate(parts):
        where = ".".join(parts[:i]) or "the case"
        container = next((c for c in _candidates(annotation)
                          if (isinstance(c, type) and issubclass(c, BaseModel))
                          or typing.get_origin(c) in (dict, list)), None)
        if container is None:
            raise InputError(f"--vary {key}: {where} is a value, it has no key '{part}'")
        origin = typing.get_origin(container)
        if origin is dict:
            names = sorted(node) if isinstance(node, dict) else []
            value_type = typing.get_args(container)[1]
            if part not in names and not _all_defaults(value_type):
                raise InputError(f"--vary {key}: the case has no '{part}' in {where} (it has: "
                                 f"{', '.join(names) or 'none'}){_closest(part, names)}")
            # an entry with every key defaulted (a line of the section not under `lines`) may
            # be new: the member's validation checks its name
            annotation, node = value_type, (node or {}).get(part)
        elif origin is list:
            size = len(node) if isinstance(node, list) else 0
            if not part.isdigit() or int(part) >= size:
                raise InputError(f"--vary {key}: {where} is a list of {size} item(s): give an "
                                 f"index from 0 to {size - 1} in place of '{part}'")
            annotation, node = typing.get_args(container)[0], node[int(part)]
        else:
            known = sorted(container.model_fields)
            if part not in known:
                raise InputError(f"--vary {key}: unknown key '{part}' in {where} (known keys: "
                                 f"{', '.join(known)}){_closest(part, known)}")
            annotation = container.model_fields[part].annotation
            node = node.get(part) if isinstance(node, dict) else None


def _get(data: dict, key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return node


def set_key(data: dict, key: str, value: Any) -> None:
    """Set the dotted ``key`` in ``data``, making the mappings on the way (a section the case
    leaves out, or writes as null)."""
    parts = key.split(".")
    node: Any = data
    for part in parts[:-1]:
        if isinstance(node, list):
            node = node[int(part)]
            continue
        if not isinstance(node.get(part), (dict, list)):
            node[part] = {}
        node = node[part]
    if isinstance(node, list):
        node[int(parts[-1])] = value
    else:
        node[parts[-1]] = value


def _absolute_paths(data: dict, base_dir: Path) -> None:
    for key in PATH_KEYS:
        value = _get(data, key)
        if isinstance(value, str) and not Path(value).expanduser().is_absolute():
            set_key(data, key, str((base_dir / Path(value).expanduser()).resolve()))


# ------------------------------------------------------------------------------ the ensemble
@dataclass
class Ensemble:
    """A case and its members. ``data``: the case file's data; ``base_dir``: its folder."""

    case_path: Path
    data: dict
    base_dir: Path
    variations: list[Variation]
    n_seeds: int
    members: list[Member]

    def spec(self) -> dict:
        """What ``DIR/ensemble.json`` holds; two commands with the same :meth:`identity` are
        the same ensemble."""
        return {"format": FORMAT, "version": VERSION, **self.identity(),
                "case": str(self.case_path),
                "members": [asdict(m) for m in self.members]}

    def identity(self) -> dict:
        from slidesim.case import canonical_sha256

        return json.loads(json.dumps({
            "case_sha256": canonical_sha256(self.data),
            "vary": [{"key": v.key, "values": list(v.values)} for v in self.variations],
            "seeds": self.n_seeds}))

    def member_data(self, member: Member) -> dict:
        """The member's case data: its values and seeds set, paths absolute."""
        data = copy.deepcopy(self.data)
        for key, value in member.values.items():
            set_key(data, key, value)
        set_key(data, SEED_KEY, member.seed)
        set_key(data, DEPOSITION_SEED_KEY, member.deposition_seed)
        _absolute_paths(data, self.base_dir)
        return data

    def member_text(self, member: Member) -> str:
        """The member's case file."""
        import yaml

        head = (f"# member {member.id} of an ensemble of {self.case_path}\n"
                f"# {member.label()}, deposition seed {member.deposition_seed}\n")
        return head + yaml.safe_dump(self.member_data(member), sort_keys=False,
                                     default_flow_style=None, allow_unicode=True, width=100)


def _int_or_none(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _members(data: dict, variations: list[Variation], n_seeds: int) -> list[Member]:
    combos = list(itertools.product(*(v.values for v in variations)))
    width_c, width_s = len(str(len(combos) - 1)), len(str(n_seeds - 1))
    members = []
    for ci, combo in enumerate(combos):
        values = {v.key: value for v, value in zip(variations, combo)}
        varied_run = _int_or_none(values.get(SEED_KEY))
        run_seed = varied_run if varied_run is not None else (
            _int_or_none(_get(data, SEED_KEY)) or 0)
        deposition = _int_or_none(values.get(DEPOSITION_SEED_KEY))
        if deposition is None and SEED_KEY not in values:
            deposition = _int_or_none(_get(data, DEPOSITION_SEED_KEY))
        deposition = run_seed if deposition is None else deposition
        for k in range(n_seeds):
            members.append(Member(f"c{ci:0{width_c}d}-s{k:0{width_s}d}", ci, values,
                                  run_seed + k, deposition + k))
    return members


def build_ensemble(case_path: str | Path, vary: list[str], n_seeds: int) -> Ensemble:
    """Read the case and ``--vary`` texts, make the members and validate each member's case.

    Raises :class:`InputError` for a bad ``--vary`` or seed count, and
    :class:`~slidesim.case.CaseError` for a bad case or a member whose case is invalid (every
    such member's problems, each message naming the member).
    """
    from slidesim.case import CaseError, Problem, load_case, parse_case
    from slidesim.yaml_input import load_yaml

    if n_seeds < 1:
        raise InputError(f"--seeds {n_seeds}: give at least 1 seed")
    case = load_case(case_path).case  # the case itself first: its own errors name its file
    case_path = Path(case.source_path)
    data = load_yaml(case.source_text)
    variations = [parse_vary(text) for text in vary]
    keys = [v.key for v in variations]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise InputError(f"--vary {repeated[0]} is given twice: list all its values in one --vary")
    for v in variations:
        check_key(data, v.key)
    ensemble = Ensemble(case_path, data, case.base_dir, variations, n_seeds,
                        _members(data, variations, n_seeds))
    problems = []
    for member in ensemble.members:
        text = ensemble.member_text(member)
        try:
            parse_case(load_yaml(text), base_dir=case.base_dir, source_text=text)
        except CaseError as exc:
            problems += [Problem(p.path, f"member {member.id} ({member.label()}): {p.message}",
                                 p.fix) for p in exc.problems]
    if problems:
        raise CaseError(problems, f"{case_path} with --vary {' --vary '.join(vary)}")
    return ensemble
