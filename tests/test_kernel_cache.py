"""The kernels' numba cache follows the package's sources (see slidesim/__init__.py)."""

import os
import subprocess
import sys
from pathlib import Path


def _cache_dir(env) -> str:
    code = "import slidesim, numba; print(numba.config.CACHE_DIR)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return out.stdout.strip()


def test_the_cache_folder_is_named_by_the_sources_and_a_user_setting_wins(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    folder = Path(_cache_dir(env))
    assert folder.parent == tmp_path / "slidesim" / "numba" and folder.is_dir()
    assert len(folder.name) == 16 and _cache_dir(env) == str(folder)  # stable for one source
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    assert _cache_dir(env) == str(tmp_path / "mine")


def test_an_unwritable_cache_home_falls_back_to_numba_s_default(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    env["XDG_CACHE_HOME"] = str(blocked)
    assert _cache_dir(env) == ""
