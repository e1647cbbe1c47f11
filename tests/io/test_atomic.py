"""slidesim.io.atomic: whole files or nothing, never through a planted link (issue 18, defect 11)."""

from __future__ import annotations

import os
import stat

import pytest

from slidesim.io.atomic import atomic_path, write_text


def _temporaries(folder):
    return [p for p in folder.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("name", ["summary.json", "result.h5", "checkpoint.npz"])
def test_a_link_at_the_old_fixed_temporary_name_is_not_followed(tmp_path, name):
    """Earlier versions wrote NAME.tmp and renamed it: a link planted there had its target
    overwritten. The helper makes its own unpredictable name with O_EXCL."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / f"{name}.tmp").symlink_to(victim)
    with atomic_path(tmp_path / name) as tmp:
        assert not tmp.is_symlink() and tmp.parent == tmp_path
        tmp.write_text("new")
    assert victim.read_text() == "precious"
    assert (tmp_path / name).read_text() == "new" and not (tmp_path / name).is_symlink()
    write_text(tmp_path / name, "newer")
    assert victim.read_text() == "precious" and (tmp_path / name).read_text() == "newer"


def test_an_error_mid_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk on fire"):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk on fire")
    assert target.read_text() == "old"
    assert _temporaries(tmp_path) == []


def test_interrupt_mid_write_leaves_no_temporary(tmp_path):
    target = tmp_path / "result.h5"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"x" * 100)
            raise KeyboardInterrupt
    assert not target.exists() and _temporaries(tmp_path) == []


def test_permissions_are_ordinary_and_respect_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        write_text(tmp_path / "a.json", "{}")
        with atomic_path(tmp_path / "b.h5") as tmp:
            tmp.write_bytes(b"data")
    finally:
        os.umask(old)
    for name in ("a.json", "b.h5"):
        # 0o644 less the umask 0o027: 0o640 (mkstemp alone would give 0o600)
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640, name
