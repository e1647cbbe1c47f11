"""The documentation site builds with ``mkdocs build --strict`` (mkdocs.yml): every page of docs/
is in the navigation, and every link and anchor resolves."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _require_mkdocs() -> None:
    for module in ("mkdocs", "material", "mkdocs_jupyter"):
        pytest.importorskip(module, reason=f"{module} is not installed (pip install -e '.[docs]')")


def _build(config: Path, site: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}  # the theme's banner, not a build warning
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
                           str(config), "--site-dir", str(site)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def _nav_pages(nav) -> list[str]:
    pages = []
    for entry in nav:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += _nav_pages(value) if isinstance(value, list) else [value]
    return pages


def test_site_builds_strict(tmp_path):
    _require_mkdocs()
    result = _build(ROOT / "mkdocs.yml", tmp_path / "site")
    assert result.returncode == 0, result.stderr
    assert "WARNING" not in result.stderr, result.stderr
    home = (tmp_path / "site" / "index.html").read_text(encoding="utf-8")
    assert "Quick start" in home and "--8&lt;--" not in home  # the README, included
    notebook = (tmp_path / "site" / "notebooks" / "jiufengershan" / "index.html").read_text(
        encoding="utf-8")
    assert "1953 disks" in notebook and "data:image/png" in notebook  # with its committed outputs
    assert (tmp_path / "site" / "cli" / "index.html").is_file()


def test_every_page_is_in_the_nav():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*")
             if p.suffix in (".md", ".ipynb") and ".ipynb_checkpoints" not in p.parts}
    assert pages == set(_nav_pages(config["nav"]))


def test_a_broken_link_fails_the_build(tmp_path):
    """Strictness is real: a link out of docs/ or to a missing anchor stops the build (one
    build, each mistake named)."""
    _require_mkdocs()
    mistakes = {
        "[the cases](../cases/jiufengershan/README.md)": "not found among documentation files",
        "[a section](sections.md#no-such-heading)": "does not contain an anchor",
    }
    docs = tmp_path / "docs"
    shutil.copytree(DOCS, docs, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    with open(docs / "api.md", "a", encoding="utf-8") as page:
        page.write("".join(f"\nSee {link}.\n" for link in mistakes))
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    config["docs_dir"] = str(docs)
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    result = _build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert result.returncode != 0
    for link, words in mistakes.items():
        assert words in result.stderr and link.split("(")[1].rstrip(")") in result.stderr, \
            result.stderr
