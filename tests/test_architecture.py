"""The package's import graph (docs/architecture.md): no circle, no import from a higher layer,
and the picture in the docs generated from the code as it is."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))

import gen_import_graph as graph  # noqa: E402

RUN_MODULES = ("run", "case", "labtests", "checks", "cli")
"""Layers that engine/, io/ and loads/ must never import."""


def test_no_import_circle():
    assert graph.cycles(graph.module_graph()) == []


def test_a_circle_is_found():
    modules = {"slidesim.a": {"slidesim.b"}, "slidesim.b": {"slidesim.c"},
               "slidesim.c": {"slidesim.a"}, "slidesim.d": {"slidesim.a"}}
    assert graph.cycles(modules) == [["slidesim.a", "slidesim.b", "slidesim.c"]]


def test_engine_io_and_loads_do_not_import_the_run_modules():
    found = [(m, d) for m, deps in graph.module_graph().items() for d in deps
             if graph.layer_of(m) in ("engine", "io", "loads")
             and graph.layer_of(d) in RUN_MODULES]
    assert found == []


def test_the_engine_imports_only_the_core():
    found = [(m, d) for m, deps in graph.module_graph().items() for d in deps
             if graph.layer_of(m) == "engine" and graph.layer_of(d) not in ("engine", "core")]
    assert found == []


def test_no_module_imports_from_a_higher_layer():
    assert graph.upward_imports(graph.module_graph()) == []


def test_lazy_imports_count_and_type_checking_ones_do_not(tmp_path, monkeypatch):
    package = tmp_path / "slidesim"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "low.py").write_text("def f():\n    from slidesim import high\n")
    (package / "high.py").write_text(
        "from typing import TYPE_CHECKING\nimport slidesim.low\n"
        "if TYPE_CHECKING:\n    from slidesim.cli import main\n")
    (package / "cli.py").write_text("")
    monkeypatch.setattr(graph, "ROOT", tmp_path)
    monkeypatch.setattr(graph, "PACKAGE", package)
    found = graph.module_graph()
    assert found["slidesim.low"] == {"slidesim.high"}
    assert found["slidesim.high"] == {"slidesim.low"}
    assert graph.cycles(found) == [["slidesim.high", "slidesim.low"]]


def test_docs_architecture_shows_the_current_graph():
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert graph.generated_section() in text, (
        "docs/architecture.md is out of date: run `python docs/gen_import_graph.py`")


def test_every_module_has_a_layer():
    for module in graph.modules():
        assert graph.layer_of(module) in graph.LAYERS


def test_the_tests_mirror_the_package_s_folders():
    """Every subpackage with modules of its own (engine/, case/, run/, ...) has its folder of
    tests of the same name (STYLE 12)."""
    packages = sorted(init.parent.name for init in (ROOT / "slidesim").glob("*/__init__.py")
                      if any(p.name != "__init__.py" for p in init.parent.glob("*.py")))
    assert len(packages) >= 9
    assert [name for name in packages if not list((ROOT / "tests" / name).glob("test_*.py"))] == []
