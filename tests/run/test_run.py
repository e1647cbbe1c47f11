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

ROOT = Path(__file__).resolve().parents[2]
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
    from slidesim.report.summary_keys import SUMMARY_KEYS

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


def test_case_identity_ignores_comments_but_not_content():
    """--resume checks the case by what it says: a comment or a layout change keeps its
    identity (a checkpoint stays usable), a changed value does not."""
    from pathlib import Path

    from slidesim.case import parse_case
    from slidesim.run import case_identity

    path = ROOT / "cases" / "jiufengershan" / "quick.yaml"
    text = path.read_text()

    def identity(t):
        return case_identity(parse_case(load_yaml(t), base_dir=path.parent, source_text=t).case)

    commented = "# a note added after the run started\n" + text.replace("\n", "  \n", 3)
    assert identity(commented) == identity(text)
    assert "rise_rate_m_s: 0.5 " in text
    assert identity(text.replace("rise_rate_m_s: 0.5 ", "rise_rate_m_s: 0.3 ")) != identity(text)


# ------------------------------------------------------------------ issue 18: hostile inputs
def _quick(tmp_path, **kwargs):
    """A 0.02 s run of the tiny scene (10 steps), checkpoint every 5 steps, nothing slow."""
    kwargs.setdefault("until", 0.01)
    return run_scene(tiny_scene(duration=0.02, checkpoint_every=5), tmp_path, vtk=False,
                     progress=False, figures=False, **kwargs)


class _Exploit:
    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_resume_never_unpickles_a_crafted_checkpoint(tmp_path):
    """Defect 1: --resume ran pickle.load on checkpoint.pkl, so a crafted file ran code."""
    import pickle

    from slidesim.errors import InputError

    marker = tmp_path / "pwned"
    for name in {CHECKPOINT_NAME, "checkpoint.pkl"}:
        (tmp_path / name).write_bytes(pickle.dumps({"format": 1, "x": _Exploit(marker)}))
    with pytest.raises(InputError, match="pickle"):
        run_scene(tiny_scene(duration=0.02), tmp_path, resume=True, vtk=False, progress=False,
                  figures=False)
    assert not marker.exists(), "the checkpoint's code ran"


@pytest.mark.parametrize("how", ["empty", "truncated", "garbage"])
def test_resume_refuses_a_damaged_checkpoint(tmp_path, how):
    """Defect 1: an empty or corrupt checkpoint gave a traceback (EOFError: click's 'Aborted!')."""
    from slidesim.errors import InputError

    _quick(tmp_path)
    ckpt = tmp_path / CHECKPOINT_NAME
    data = ckpt.read_bytes()
    ckpt.write_bytes({"empty": b"", "truncated": data[: len(data) // 2],
                      "garbage": b"\x13\x37" * 999}[how])
    with pytest.raises(InputError, match=f"{ckpt}.*without --resume"):
        run_scene(tiny_scene(duration=0.02), tmp_path, resume=True, vtk=False, progress=False,
                  figures=False)


def test_checkpoint_round_trips_every_state(tmp_path):
    """The npz checkpoint holds what the pickle held: the simulation, the loads' and modifiers'
    state, the recorder and the last step's statistics (so the stop criterion sees the same)."""
    from slidesim.io import checkpoint

    result = _quick(tmp_path)
    state = checkpoint.read(tmp_path / CHECKPOINT_NAME, {"scene": "tiny-v1", "case": ""})
    assert state["steps_done"] == result.summary["n_steps"] == 5
    assert state["stats"]["t"] == pytest.approx(0.01, abs=1e-9)
    attrs = [o.get("attributes", {}) for o in state["objects"]]
    assert any("switched_off" in a for a in attrs) and any("weakened_latch" in a for a in attrs)
    rec = state["recorder"]
    assert len(rec["steps"]["time"]) == 5 and len(rec["frames"]["position"]) == 1


def _nan_at_step(k):
    def hook(sim, _count=[0]):
        _count[0] += 1
        if _count[0] == k:
            sim.disks.v[0] = np.nan
    return hook


def test_divergence_keeps_its_error_with_figures_and_vtk(tmp_path):
    """Defect 4: after a divergence the figures formatted runout_front_m = None (TypeError):
    the user got that, a partial folder and no summary.json."""
    from slidesim.errors import SolverDivergedError

    scene = tiny_scene(duration=0.3)
    scene.hooks.append(_nan_at_step(60))  # after the frame at 0.1 s (step 50)
    with pytest.raises(SolverDivergedError, match="diverged.*summary.json"):
        run_scene(scene, tmp_path, vtk=True, progress=False, figures=True)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "diverged" and "non-finite" in s["error"]
    assert s["n_steps"] == 59


def test_output_folder_is_checked_writable_before_any_step(tmp_path):
    """Defect 7: an unwritable --out failed with PermissionError after the whole run."""
    from slidesim.errors import InputError

    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o500)
    scene = tiny_scene(duration=0.02)
    try:
        with pytest.raises(InputError, match=f"{out} cannot be written .*--out"):
            run_scene(scene, out, vtk=False, progress=False, figures=False)
    finally:
        out.chmod(0o700)
    assert scene.sim.n_steps == 0


def test_a_folder_holding_a_run_is_refused_unless_overwrite(tmp_path):
    """Defect 8: a run into a folder holding another run overwrote it silently and left stale
    VTK frames."""
    from slidesim.errors import InputError

    run_scene(tiny_scene(duration=0.02), tmp_path, vtk=True, progress=False, figures=False)
    assert (tmp_path / "vtk" / "open_in_paraview.py").is_file()
    assert any((tmp_path / "vtk").glob("contacts_*.vtu"))
    stale = tmp_path / "vtk" / "frame_00042.vtu"
    stale.write_text("a frame of an older, longer run")
    mine = tmp_path / "notes.txt"
    mine.write_text("the user's own file")
    (tmp_path / "vtk" / "my_view.pvsm").write_text("a ParaView state")
    with pytest.raises(InputError, match="holds a run already .*--overwrite"):
        run_scene(tiny_scene(duration=0.02), tmp_path, vtk=False, progress=False, figures=False)
    run_scene(tiny_scene(duration=0.02), tmp_path, vtk=False, progress=False, figures=False,
              overwrite=True)
    assert not stale.exists() and not (tmp_path / "vtk" / "result.pvd").exists()
    vtk_left = sorted(p.name for p in (tmp_path / "vtk").iterdir())
    assert vtk_left == ["my_view.pvsm"], vtk_left  # every series and the script removed
    assert mine.read_text() == "the user's own file"
    assert (tmp_path / "vtk" / "my_view.pvsm").is_file()
    assert json.loads((tmp_path / "summary.json").read_text())["n_steps"] == 10


def test_a_second_run_into_a_locked_folder_stops_at_once(tmp_path):
    """Defect 8: two runs into one folder had no lock."""
    from filelock import FileLock

    from slidesim.errors import InputError
    from slidesim.io.folders import LOCK_NAME

    scene = tiny_scene(duration=0.02)
    with FileLock(tmp_path / LOCK_NAME):  # another run holds the folder
        with pytest.raises(InputError, match="in use by another slidesim run"):
            run_scene(scene, tmp_path, vtk=False, progress=False, figures=False)
    assert scene.sim.n_steps == 0


def test_links_at_the_old_temporary_names_are_not_followed(tmp_path):
    """Defect 11: a link planted at summary.json.tmp had its target overwritten."""
    victim = tmp_path.parent / f"{tmp_path.name}-victim.txt"
    victim.write_text("precious")
    for name in ("summary.json", "result.h5", "checkpoint.pkl", CHECKPOINT_NAME):
        (tmp_path / f"{name}.tmp").symlink_to(victim)
    _quick(tmp_path)
    assert victim.read_text() == "precious"
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "until"


def test_ctrl_c_checkpoints_the_step_and_resumes_to_the_same_result(reference, tmp_path):
    """Defect 14 / Ctrl-C: the first SIGINT ends the run at the end of its step with a
    checkpoint of that step (not only the last periodic one), and --resume from it gives the
    uninterrupted result."""
    import signal as signals

    from slidesim.io import checkpoint

    def interrupt(sim, _count=[0]):
        _count[0] += 1
        if _count[0] == 130:  # between the periodic checkpoints at 100 and 200 steps
            signals.raise_signal(signals.SIGINT)

    scene = tiny_scene()
    scene.hooks.append(interrupt)
    with pytest.raises(KeyboardInterrupt):
        run_scene(scene, tmp_path, vtk=False, progress=False, figures=False)
    state = checkpoint.read(tmp_path / CHECKPOINT_NAME, {"scene": "tiny-v1", "case": ""})
    assert state["steps_done"] == 130
    assert signals.getsignal(signals.SIGINT) is signals.default_int_handler  # restored
    run_scene(tiny_scene(), tmp_path, resume=True, vtk=False, progress=False, figures=False)
    _assert_same_run(reference, tmp_path)
