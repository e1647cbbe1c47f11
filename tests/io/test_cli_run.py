"""``slidesim run``: exit codes, and a full run of a tiny case when the preparation is there."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from slidesim.cli_run import run_command

ROOT = Path(__file__).resolve().parents[2]


def test_bad_case_exits_2():
    broken = ROOT / "cases" / "broken" / "unknown_key.yaml"
    result = CliRunner().invoke(run_command, [str(broken), "--out", "/tmp/never", "--json"])
    assert result.exit_code == 2
    assert json.loads(result.stdout)["ok"] is False


def test_missing_case_exits_2(tmp_path):
    result = CliRunner().invoke(run_command, [str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2


CASE = Path(__file__).resolve().parent / "data" / "tiny_case.yaml"


def _run(*args):
    return CliRunner().invoke(run_command, [str(CASE), *args], catch_exceptions=False)


def test_run_case_end_to_end_and_resume(tmp_path):
    pytest.importorskip("slidesim.scene.prepare")
    cache = str(tmp_path / "cache")
    full = _run("--out", str(tmp_path / "full"), "--cache-dir", cache, "--json", "--no-vtk")
    assert full.exit_code == 0, full.output
    s = json.loads(full.stdout)
    assert s["status"] == "equilibrium" and s["n_disks"] > 10
    assert s["sim_time_s"] >= 0.5 - 1e-9  # not before the water table stopped rising
    assert s["prepared_from_cache"] is False
    part = _run("--out", str(tmp_path / "part"), "--cache-dir", cache, "--until", "0.2",
                "--json", "--no-vtk")
    assert json.loads(part.stdout)["status"] == "until"
    assert json.loads(part.stdout)["prepared_from_cache"] is True
    done = _run("--out", str(tmp_path / "part"), "--cache-dir", cache, "--resume", "--json",
                "--no-vtk")
    assert done.exit_code == 0, done.output
    from slidesim.io.hdf5 import read_result

    a = read_result(tmp_path / "full" / "result.h5")["frames/position"][-1]
    b = read_result(tmp_path / "part" / "result.h5")["frames/position"][-1]
    assert abs(a - b).max() <= 1e-9 * abs(a).max()
    assert "tiny runner test case" in read_result(tmp_path / "part" / "result.h5").case_text


def test_resume_without_checkpoint_exits_2(tmp_path):
    pytest.importorskip("slidesim.scene.prepare")
    r = _run("--out", str(tmp_path), "--cache-dir", str(tmp_path / "c"), "--resume", "--json")
    assert r.exit_code == 2
    assert "no checkpoint" in json.loads(r.stdout)["error"]


# ------------------------------------------------------------------ issue 18: hostile inputs
@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A scene cache holding the tiny case's preparation (made once for this module)."""
    path = tmp_path_factory.mktemp("cache")
    first = _run("--out", str(tmp_path_factory.mktemp("first")), "--cache-dir", str(path),
                 "--json", "--no-vtk", "--until", "0.01")
    assert first.exit_code == 0, first.output
    return path


def _entries(folder: Path) -> list[Path]:
    return list(folder.glob("*.npz")) if folder.is_dir() else []


def test_a_crafted_checkpoint_is_refused_with_exit_2(tmp_path, cache):
    import pickle

    marker = tmp_path / "pwned"
    (tmp_path / "checkpoint.pkl").write_bytes(pickle.dumps(type("X", (), {
        "__reduce__": lambda self: (open, (str(marker), "w"))})()))
    r = _run("--out", str(tmp_path), "--cache-dir", str(cache), "--resume", "--json")
    assert r.exit_code == 2, r.output
    error = json.loads(r.stdout)["error"]
    assert "checkpoint.pkl" in error and "without --resume" in error
    assert not marker.exists()


def test_unwritable_out_is_refused_before_the_preparation(tmp_path):
    """Defect 7: the whole preparation and simulation ran before the write failed. (An --out
    below a regular file cannot be made, for root too.)"""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    cache_dir = tmp_path / "cache"
    r = _run("--out", str(blocker / "out"), "--cache-dir", str(cache_dir), "--json")
    assert r.exit_code == 2, r.output
    assert "output folder (--out)" in json.loads(r.stdout)["error"]
    assert _entries(cache_dir) == []  # nothing was prepared


def test_unwritable_cache_is_refused_before_the_preparation(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    r = _run("--out", str(tmp_path / "out"), "--cache-dir", str(blocker / "cache"), "--json")
    assert r.exit_code == 2, r.output
    error = json.loads(r.stdout)["error"]
    assert "scene cache folder" in error and "--cache-dir" in error
    assert not (tmp_path / "out" / "result.h5").exists()


def test_read_only_out_folder_is_refused_before_the_preparation(tmp_path):
    import os

    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o500)
    try:
        r = _run("--out", str(out), "--cache-dir", str(tmp_path / "cache"), "--json")
    finally:
        out.chmod(0o700)
    assert r.exit_code == 2 and "permission denied" in json.loads(r.stdout)["error"]
    assert _entries(tmp_path / "cache") == []


def test_a_second_run_into_the_same_folder_fails_at_once(tmp_path):
    """Defect 8: no lock; two runs into one folder mixed their files."""
    from filelock import FileLock

    from slidesim.io.folders import LOCK_NAME

    cache_dir = tmp_path / "cache"
    with FileLock(tmp_path / LOCK_NAME):  # the first run, still going
        r = _run("--out", str(tmp_path), "--cache-dir", str(cache_dir), "--json")
    assert r.exit_code == 2, r.output
    assert "in use by another slidesim run" in json.loads(r.stdout)["error"]
    assert _entries(cache_dir) == []


def test_a_run_is_not_overwritten_without_overwrite(tmp_path, cache):
    args = ("--out", str(tmp_path), "--cache-dir", str(cache), "--json", "--no-vtk",
            "--until", "0.01")
    assert _run(*args).exit_code == 0
    again = _run(*args)
    assert again.exit_code == 2 and "--overwrite" in json.loads(again.stdout)["error"]
    assert _run(*args, "--overwrite").exit_code == 0
    both = _run(*args, "--overwrite", "--resume")
    assert both.exit_code == 2 and "give one of them" in json.loads(both.stdout)["error"]


def test_ctrl_c_exits_130_with_a_true_resume_hint(tmp_path, cache, monkeypatch):
    """Ctrl-C: exit 130, the --resume command, and a checkpoint for it to resume (the tiny
    case's 120 steps are fewer than its periodic checkpoint interval)."""
    import signal

    import slidesim.run as run_module

    original = run_module.scene_from_case

    def with_interrupt(*args, **kwargs):
        scene = original(*args, **kwargs)
        count = [0]

        def press_ctrl_c(sim):
            count[0] += 1
            if count[0] == 7:
                signal.raise_signal(signal.SIGINT)

        scene.hooks.append(press_ctrl_c)
        return scene

    monkeypatch.setattr(run_module, "scene_from_case", with_interrupt)
    r = _run("--out", str(tmp_path), "--cache-dir", str(cache), "--json", "--no-vtk")
    assert r.exit_code == 130, r.output
    out = json.loads(r.stdout)
    assert "--resume" in out["error"] and str(tmp_path) in out["error"]
    assert (tmp_path / "checkpoint.npz").is_file()
    monkeypatch.setattr(run_module, "scene_from_case", original)
    done = _run("--out", str(tmp_path), "--cache-dir", str(cache), "--json", "--no-vtk",
                "--resume")
    assert done.exit_code == 0, done.output
    assert json.loads(done.stdout)["status"] == "equilibrium"


def _case_with(tmp_path: Path, relaxation_extra: str) -> Path:
    import yaml

    data = yaml.safe_load(CASE.read_text())
    data["run"]["preparation"]["relaxation"]["max_time_s"] = 0.05  # far too short to relax
    data["run"]["preparation"]["relaxation"].update(yaml.safe_load(relaxation_extra) or {})
    path = tmp_path / "unrelaxed.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_slope_that_did_not_relax_stops_the_run_with_exit_3(tmp_path):
    """Defect 15: run warned and went on to report a critical water height, exit 0."""
    case = _case_with(tmp_path, "")
    r = CliRunner().invoke(run_command, [str(case), "--out", str(tmp_path / "out"),
                                         "--cache-dir", str(tmp_path / "c"), "--json"])
    assert r.exit_code == 3, r.output
    error = json.loads(r.stdout)["error"]
    assert "max_time_s = 0.05" in error and "threshold" in error
    assert "allow_unrelaxed: true" in error
    assert not (tmp_path / "out" / "summary.json").exists()


def test_an_unrelaxed_slope_runs_when_the_case_allows_it(tmp_path):
    case = _case_with(tmp_path, "{allow_unrelaxed: true}")
    r = CliRunner().invoke(run_command, [str(case), "--out", str(tmp_path / "out"),
                                         "--cache-dir", str(tmp_path / "c"), "--json",
                                         "--no-vtk", "--until", "0.05"])
    assert r.exit_code == 0, r.output
    s = json.loads(r.stdout)
    assert s["status"] == "until_unrelaxed" and s["preparation_relaxed"] is False
