"""The installed package carries its data: a wheel built from the checkout holds the bundled
calibration table, and ``slidesim calibrate`` finds it without a source checkout."""

import shutil
import subprocess
import sys
import zipfile

import pytest

from slidesim import calibration


def test_default_table_is_package_data():
    assert calibration.DEFAULT_TABLE.is_file()
    assert calibration.DEFAULT_TABLE.parent.name == "data"
    assert calibration.DEFAULT_TABLE.parent.parent.name == "slidesim"
    assert calibration.load_table(calibration.DEFAULT_TABLE)["points"]


def test_wheel_contains_the_calibration_table(tmp_path):
    root = calibration.DEFAULT_TABLE.parents[2]
    source = tmp_path / "source"  # a copy: pip builds in the tree it is given
    shutil.copytree(root / "slidesim", source / "slidesim",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(root / name, source / name)
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(tmp_path / "dist"), str(source)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    wheel = next((tmp_path / "dist").glob("slidesim-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "slidesim/data/calibration_table_small.json" in names
