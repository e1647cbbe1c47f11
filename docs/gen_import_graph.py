"""The import graph of the package, for docs/architecture.md and its test.

``python docs/gen_import_graph.py`` rewrites the generated part of docs/architecture.md (between
the ``import-graph`` markers): the imports between the package's layers, as a Mermaid graph.
:func:`module_graph` gives the module-level graph the test checks (tests/test_architecture.py):
every ``import`` statement counts, at the top of a module or inside a function (a lazy import
is still a dependency), except those under ``if TYPE_CHECKING:`` (annotations only).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "slidesim"
DOC = ROOT / "docs" / "architecture.md"
BEGIN, END = "<!-- import-graph:begin -->", "<!-- import-graph:end -->"

LAYERS = {
    "core": "state, interactions, errors, cluster",
    "engine": "engine/ (numba kernels)",
    "loads": "loads/",
    "stepping": "step, simulation, scene_edits, time_step",
    "analysis": "analysis/",
    "scene": "scene/, packing",
    "io": "io/",
    "case": "case/, yaml_input, scene.prepare, calibration_table, strength_targets",
    "labtests": "labtests/, calibration, calibration_spec",
    "report": "report/",
    "run": "run/, ensemble*",
    "checks": "verification*, bench*",
    "cli": "cli*",
}
"""The layers, bottom to top: a module imports from its own layer or the ones below."""

LAYER_OF = {
    "state": "core", "interactions": "core", "errors": "core", "strict_types": "core",
    "step": "stepping", "simulation": "stepping", "solver_settings": "stepping",
    "scene_edits": "stepping",
    "time_step": "stepping", "interrupts": "stepping", "packing": "scene",
    "case": "case", "case_template": "case", "calibration_spec": "labtests",
    "yaml_input": "case", "scene.prepare": "case", "calibration": "labtests",
    "calibration_table": "case", "strength_targets": "case", "cluster": "core",
    "ensemble": "run", "ensemble_spec": "run", "ensemble_table": "run",
}
"""Modules outside the folder their layer is named after (``slidesim.`` left out)."""


def layer_of(module: str) -> str:
    """The layer of a module ``slidesim.x.y`` (see :data:`LAYERS`)."""
    name = module.partition(".")[2]
    if name in LAYER_OF:
        return LAYER_OF[name]
    head = name.partition(".")[0]
    if not head:
        return "core"  # the package itself
    if head in ("engine", "loads", "scene", "labtests", "analysis", "io", "case", "report"):
        return head
    if head.startswith("cli"):
        return "cli"
    if head.startswith(("verification", "bench")):
        return "checks"
    if head.startswith("run"):
        return "run"
    raise KeyError(f"{module}: no layer; add it to LAYER_OF in docs/gen_import_graph.py")


def modules() -> dict[str, Path]:
    """Module name → file, for every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def _targets(node, module: str, is_package: bool, known: set[str]) -> list[str]:
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            anchor = module.split(".")
            anchor = anchor if is_package else anchor[:-1]
            anchor = anchor[:len(anchor) - node.level + 1]
            base = ".".join(anchor + ([base] if base else []))
        names = [f"{base}.{alias.name}" for alias in node.names] + [base]
    out = []
    for name in names:
        while name and name not in known:  # an attribute: its module
            name = name.rpartition(".")[0]
        if name and name.startswith("slidesim"):
            out.append(name)
    return out


def module_graph() -> dict[str, set[str]]:
    """Module → the package's modules it imports (itself and its own package excluded)."""
    mods = modules()
    known = set(mods)
    graph = {}
    for module, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _type_checking_lines(tree)
        deps = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and node.lineno not in skip:
                deps.update(_targets(node, module, path.name == "__init__.py", known))
        deps.discard(module)
        if path.name != "__init__.py":
            deps.discard(module.rpartition(".")[0])  # a module's own package: no real edge
        graph[module] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def layer_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Layer → the layers it imports."""
    out = {layer: set() for layer in LAYERS}
    for module, deps in graph.items():
        for dep in deps:
            if layer_of(dep) != layer_of(module):
                out[layer_of(module)].add(layer_of(dep))
    return out


def upward_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(module, imported module) pairs where the import goes to a higher layer."""
    rank = {layer: k for k, layer in enumerate(LAYERS)}
    return sorted((m, d) for m, deps in graph.items() for d in deps
                  if rank[layer_of(d)] > rank[layer_of(m)])


def mermaid(graph: dict[str, set[str]]) -> str:
    """The layer graph as a Mermaid block (an arrow: "imports")."""
    layers = layer_graph(graph)
    lines = ["```mermaid", "graph BT"]
    for layer, label in LAYERS.items():
        lines.append(f'  {layer}["{label}"]')
    for layer in LAYERS:
        for dep in sorted(layers[layer], key=list(LAYERS).index):
            lines.append(f"  {layer} --> {dep}")
    lines.append("```")
    return "\n".join(lines)


def generated_section(graph: dict[str, set[str]] | None = None) -> str:
    graph = module_graph() if graph is None else graph
    n_edges = sum(len(d) for d in graph.values())
    return (f"{BEGIN}\n{mermaid(graph)}\n\n{len(graph)} modules, {n_edges} imports between "
            f"them, no circle (generated by `python docs/gen_import_graph.py`; checked by "
            f"`tests/test_architecture.py`).\n{END}")


def main() -> int:
    graph = module_graph()
    found = cycles(graph)
    for component in found:
        print("import circle:", " ↔ ".join(component), file=sys.stderr)
    text = DOC.read_text(encoding="utf-8")
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    DOC.write_text(head + generated_section(graph) + tail, encoding="utf-8")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
