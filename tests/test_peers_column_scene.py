"""The packing export and the measures shared with the YADE and Siconos scripts
(``benchmarks/peers/column_scene.py``); neither peer is needed."""

import importlib.util
import zipfile
from pathlib import Path

import numpy as np
import pytest

from slidesim import bench_column

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "peers" / "column_scene.py"
spec = importlib.util.spec_from_file_location("column_scene", PATH)
column_scene = importlib.util.module_from_spec(spec)
spec.loader.exec_module(column_scene)


def test_packing_round_trip_without_pickle(tmp_path):
    x, r, width = bench_column.column(60, 1.0)
    lines = {"floor": [(0.0, 0.0), (width + 400.0, 0.0)], "left": [(0.0, 30.0), (0.0, 0.0)]}
    path = column_scene.write_packing(tmp_path / "p.npz", x, r, lines, width, mu=0.3, dt=2e-3)
    back = column_scene.read_packing(path)  # allow_pickle=False inside
    assert np.array_equal(back["x"], x) and np.array_equal(back["r"], r)
    assert back["line_names"] == ["floor", "left"]
    assert np.array_equal(back["lines"][1], [[0.0, 30.0], [0.0, 0.0]])
    assert back["width"] == width and back["mu"] == 0.3 and back["dt"] == 2e-3
    assert back["density"] == 2600.0 and back["restitution"] == 0.0
    assert list(back["front_times"]) == [1.0, 2.0, 3.0, 4.0]
    with zipfile.ZipFile(path) as z:  # plain arrays: no object dtype anywhere
        for name in z.namelist():
            with z.open(name) as f:
                assert np.lib.format.read_array(f, allow_pickle=False).dtype != object


def test_read_packing_names_missing_keys(tmp_path):
    np.savez(tmp_path / "bad.npz", x=np.zeros((1, 2)), r=np.ones(1))
    with pytest.raises(ValueError, match="missing density"):
        column_scene.read_packing(tmp_path / "bad.npz")


def test_front_and_overlaps():
    x = np.array([[1.0, 1.0], [2.9, 1.0], [10.0, 0.8]])
    r = np.array([1.0, 1.0, 1.0])
    assert column_scene.front(x, r) == 11.0
    i, j, gap = column_scene.disk_pairs(x, r)
    assert list(zip(i, j)) == [(0, 1)] and gap[0] == pytest.approx(-0.1)
    lines = np.array([[[0.0, 0.0], [100.0, 0.0]], [[0.0, 50.0], [0.0, 0.0]]])
    assert column_scene.max_overlap(x, r) == pytest.approx(0.1)
    assert column_scene.max_overlap(x, r, lines) == pytest.approx(0.2)  # disk 2 in the floor
    assert column_scene.line_gaps(x, r, lines)[0] == pytest.approx([0.0, 0.0])


def test_disk_pairs_match_brute_force():
    x, r, _ = bench_column.column(300, 1.0, seed=3)
    x = x + np.random.default_rng(0).normal(0.0, 0.05, x.shape)  # some overlaps
    i, j, gap = column_scene.disk_pairs(x, r, cutoff=0.2)
    d = np.linalg.norm(x[:, None] - x[None], axis=2) - r[:, None] - r[None]
    bi, bj = np.nonzero(np.triu(d < 0.2, k=1))
    assert sorted(zip(i, j)) == sorted(zip(bi, bj))
    assert np.allclose(np.sort(gap), np.sort(d[bi, bj]))


def test_recorder_takes_each_front_once_at_its_time():
    x = np.array([[1.0, 1.0]])
    r = np.array([1.0])
    packing = {"lines": np.zeros((0, 2, 2)), "front_times": np.array([1.0, 2.0])}
    rec = column_scene.Recorder(packing, tol=1e-3)
    for k in range(1, 1201):
        t = k * 2e-3
        rec.sample(t, x + [[t, 0.0]], r, overlap=False)
    assert rec.front_times == pytest.approx([1.0, 2.0])
    assert rec.fronts == pytest.approx([3.0, 4.0])
    assert rec.samples == 0 and rec.cpu_s >= 0.0
