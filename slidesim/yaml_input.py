"""YAML as users write it, read strictly: case files and sweep specs.

:func:`load_yaml` is ``yaml.safe_load`` (no tags that build Python objects) with two changes:

- a key given twice in one mapping is an error (PyYAML keeps the last silently);
- ``1e5``, ``2.5E-3`` and ``1_000`` are numbers. YAML 1.1, which PyYAML follows, reads a float
  only with a dot and a signed exponent (``1.0e+5``), so ``sigma_a_n_m: 1e5`` would arrive as
  the string ``"1e5"`` and a strictly typed field would refuse it.

Errors are :class:`YamlInputError` with the line and column (1-based) of the problem.
"""

from __future__ import annotations

import re

import yaml

_FLOAT = re.compile(r"""^[-+]?(?:
    [0-9][0-9_]*(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
  | \.[0-9_]+(?:[eE][-+]?[0-9]+)?
  | \.(?:inf|Inf|INF)
  | \.(?:nan|NaN|NAN)
)$""", re.X)


class YamlInputError(ValueError):
    """A YAML document that cannot be read: ``line``/``column`` (1-based) where, when known."""

    def __init__(self, message: str, line: int | None = None, column: int | None = None):
        self.line, self.column = line, column
        where = f" at line {line}, column {column}" if line is not None else ""
        super().__init__(message + where)
        self.reason = message


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys and reads exponent floats without a dot."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # keys merged from an anchor may be overridden: not duplicates
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # the base class reports the unhashable key
                if key in seen:
                    mark = key_node.start_mark
                    raise yaml.constructor.ConstructorError(
                        None, None,
                        f"key '{key}' appears twice in one mapping (first at line {seen[key]}); "
                        "keep one", mark)
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


# Replace the float resolver of the first characters a number can start with, so that the
# broader pattern above decides; ints keep their own (earlier) resolver.
_StrictLoader.yaml_implicit_resolvers = {
    ch: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:float"]
    for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT,
                                    list("-+0123456789."))


def _construct_float(loader, node):
    value = loader.construct_scalar(node).replace("_", "")
    low = value.lower()
    if low.endswith(".inf"):
        return float("-inf") if low.startswith("-") else float("inf")
    if low.endswith(".nan"):
        return float("nan")
    return float(value)


_StrictLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)


def load_yaml(text: str):
    """Parse one YAML document strictly (see the module docstring); :class:`YamlInputError`."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 — a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        if mark is None:
            raise YamlInputError(problem) from None
        raise YamlInputError(problem, mark.line + 1, mark.column + 1) from None
