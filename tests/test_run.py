"""The runner: end criteria, outputs, checkpoints and --resume (subprocess, interrupted runs)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "io" / "tiny.py"
sys.path.insert(0, str(ROOT / "tests" / "io"))

from tiny import tiny_scene  # noqa: E402

from slidesim.io.hdf5 import read_result  # noqa: E402
from slidesim.run import CHECKPOINT_NAME, RunSettings, run_scene  # noqa: E402
from slidesim.yaml_input import load_yaml


def _tiny(out: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, str(TINY), str(out), *args], env=env, check=check,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted run of the tiny scene, in a subprocess like the interrupted ones."""
    out = tmp_path_factory.mktemp("reference")
    _tiny(out)
    return out


def _final_state(out: Path):
    res = read_result(out / "result.h5")
    return res, res["frames/position"][-1], res["frames/velocity"][-1]


def _assert_same_run(a: Path, b: Path) -> None:
    ra, xa, va = _final_state(a)
    rb, xb, vb = _final_state(b)
    scale = np.max(np.abs(xa))
    assert np.max(np.abs(xa - xb)) <= 1e-9 * scale, "final positions differ after --resume"
    assert np.allclose(va, vb, rtol=1e-9, atol=1e-9 * np.max(np.abs(va)))
    assert np.array_equal(ra["frames/time"], rb["frames/time"])
    assert np.array_equal(ra["series/time"], rb["series/time"])
    np.testing.assert_allclose(ra["series/lines/SR/tangential"], rb["series/lines/SR/tangential"],
                               rtol=1e-9, atol=1e-6)
    assert ra.summary["n_steps"] == rb.summary["n_steps"]


def test_resume_after_until_matches_uninterrupted(reference, tmp_path):
    first = _tiny(tmp_path, "--until", "0.5")
    assert (tmp_path / CHECKPOINT_NAME).is_file(), first.stderr
    partial = json.loads((tmp_path / "summary.json").read_text())
    assert partial["status"] == "until"
    assert partial["sim_time_s"] == pytest.approx(0.5, abs=1e-9)
    _tiny(tmp_path, "--resume")
    _assert_same_run(reference, tmp_path)


def test_resume_after_sigkill_matches_uninterrupted(reference, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, str(TINY), str(tmp_path), "--slow"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = tmp_path / CHECKPOINT_NAME
    deadline = time.monotonic() + 300
    while not ckpt.is_file() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    killed = proc.poll() is None
    if killed:
        proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    if not killed:
        pytest.skip("the run finished before it could be killed (machine too fast for the test)")
    assert ckpt.is_file()
    assert not (tmp_path / "result.h5").exists(), "killed before the end: no result yet"
    _tiny(tmp_path, "--resume")
    _assert_same_run(reference, tmp_path)


def test_resume_without_checkpoint_is_bad_input(tmp_path):
    from slidesim.errors import InputError

    with pytest.raises(InputError, match="no checkpoint"):
        run_scene(tiny_scene(duration=0.01), tmp_path, resume=True, vtk=False, progress=False,
                  figures=False)


def test_checkpoint_of_another_scene_is_refused(tmp_path):
    from slidesim.errors import InputError

    run_scene(tiny_scene(duration=0.02, checkpoint_every=5), tmp_path, until=0.01, vtk=False,
              progress=False, figures=False)
    other = tiny_scene(duration=0.02)
    other.rebuild_id = "another"
    with pytest.raises(InputError, match="another case"):
        run_scene(other, tmp_path, resume=True, vtk=False, progress=False, figures=False)


def test_equilibrium_stop_only_after_triggers(tmp_path):
    scene = tiny_scene(duration=0.3, water=False)
    # at rest criteria that always hold: the run must still go on until the triggers end
    scene.settings = RunSettings(duration_s=0.3, stop_kinetic_energy_j=1e30,
                                 stop_max_velocity_m_s=1e30, output_interval_s=0.05,
                                 trigger_end_s=0.1, checkpoint_every=0)
    result = run_scene(scene, tmp_path, vtk=False, progress=False, figures=False)
    assert result.status == "equilibrium"
    assert result.summary["sim_time_s"] == pytest.approx(0.1, abs=scene.sim.dt * 1.01)


def test_duration_stop_and_summary_keys(tmp_path):
    from slidesim.run import SUMMARY_KEYS

    scene = tiny_scene(duration=0.1)
    result = run_scene(scene, tmp_path, vtk=True, progress=False, figures=True)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "duration"
    assert s["n_steps"] == 50
    for key, _, _ in SUMMARY_KEYS:
        assert key in s, key
    for name in ("boundary_forces", "snapshots", "deposit_profile", "energy"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 1000
    assert (tmp_path / "vtk" / "result.pvd").is_file()
    assert set(s["final_line_resultants"]) == {"SR", "BF", "SS", "HS"}
    assert result.result_path == tmp_path / "result.h5"
    # energy: the ledger closes to rounding, gravity's work is m g · Δy of the disks
    e = s["energy_balance"]
    assert e["closure_relative"] < 1e-9
    assert e["dissipated_j"] >= 0 and 0 <= e["created_fraction"] < 0.05
    res = read_result(tmp_path / "result.h5")
    first, last = res["frames/position"][0], res["frames/position"][-1]
    assert res["frames/time"][0] == 0
    np.testing.assert_allclose(e["gravity_work_j"], float(np.sum(
        res["disks/mass"] * 9.81 * (first[:, 1] - last[:, 1]))), rtol=1e-6)


def test_divergence_writes_partial_outputs_and_raises(tmp_path):
    from slidesim.errors import SolverDivergedError

    scene = tiny_scene(duration=0.2)
    scene.sim.max_velocity = 1e-6  # any motion counts as divergence
    scene.sim.disks.v[:, 1] = -1.0
    with pytest.raises(SolverDivergedError, match="partial outputs"):
        run_scene(scene, tmp_path, vtk=False, progress=False, figures=False)
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "diverged"


def test_critical_height_and_phases_definition():
    from slidesim.run import FAILURE_SPEED_M_S, phase_times

    dt = 0.01
    t = np.arange(0, 30, dt)
    # a settling transient (0.15 m/s for 2 s), a stick-slip event, then a real failure
    v = np.where(t < 2, 0.15, 0.0)
    v = np.where((t > 6) & (t < 7), 0.2, v)
    v = np.where(t > 15, 0.05, v)
    v = np.where(t > 18, 0.5, v)
    v = np.where(t > 22, 5.0, v)
    ph = phase_times(t, v, dt)
    assert ph["destabilisation"] == pytest.approx(15.2, abs=0.02)  # trailing 1 s average
    assert ph["triggering"] == pytest.approx(18.0 + 1.0 * (FAILURE_SPEED_M_S - 0.05) / 0.45, abs=0.05)
    assert ph["propagation"] > 22.0
    assert phase_times(t, np.zeros_like(t), dt)["triggering"] is None
    transient_only = phase_times(t, np.where(t < 2, 0.15, 0.0), dt)
    assert transient_only["triggering"] is None
    creeping = phase_times(t, np.where(t > 10, 0.3, 0.0), dt)
    assert creeping["triggering"] == pytest.approx(10.33, abs=0.05)
    assert creeping["propagation"] is None


def test_case_identity_ignores_comments_but_not_content():
    """--resume checks the case by what it says: a comment or a layout change keeps its
    identity (a checkpoint stays usable), a changed value does not."""
    from pathlib import Path

    from slidesim.case import parse_case
    from slidesim.run import case_identity

    path = Path(__file__).parent.parent / "cases" / "jiufengershan" / "quick.yaml"
    text = path.read_text()

    def identity(t):
        return case_identity(parse_case(load_yaml(t), base_dir=path.parent, source_text=t))

    commented = "# a note added after the run started\n" + text.replace("\n", "  \n", 3)
    assert identity(commented) == identity(text)
    assert "rise_rate_m_s: 0.5 " in text
    assert identity(text.replace("rise_rate_m_s: 0.5 ", "rise_rate_m_s: 0.3 ")) != identity(text)
