"""prepare(): the pipeline, the cache (hit, identical state, invalidation), figures, CLI."""

import json
import logging
import re
import warnings

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from slidesim.case import case_cache_key
from slidesim.cli_prepare import prepare_command
from slidesim.scene.prepare import PREPARE_FORMAT, load_scene, prepare
from slidesim.scene.relax import RelaxationWarning

from test_build import TINY, tiny_case


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    base = tmp_path_factory.mktemp("case")
    case = tiny_case(base)
    stages = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", RelaxationWarning)
        scene = prepare(case, progress=lambda stage, info: stages.append((stage, info)),
                        out_dir=base / "out")
    return case, scene, stages, base


def _step_states(sim, n=15):
    for _ in range(n):
        sim.step()
    return sim.state_dict()


def test_pipeline(prepared):
    case, scene, stages, base = prepared
    assert not scene.from_cache and scene.relaxation.reached
    assert [s for s, _ in stages[:2]] == ["deposit", "build"] and stages[-1][0] == "done"
    assert {"relax", "bonds", "cache"} <= {s for s, _ in stages}
    assert {"settle", "equilibrate"} == {i["stage"] for s, i in stages if s == "relax"}
    sim = scene.sim
    assert sim.t == 0.0 and sim.n_steps == 0 and len(sim.history.rows) == 0
    np.testing.assert_array_equal(sim.disks.x_ref, sim.disks.x)
    assert scene.bonds["disk_disk"] > 0 and scene.bonds["line:floor"] > 0
    assert scene.bonds["line:left"] == scene.bonds["line:right"] == 0
    assert sum(scene.bonds.values()) == sim.bonds.n
    assert scene.cache_key == case_cache_key(case, "relaxed")
    assert scene.cache_path == base / ".slidesim-cache" / f"{scene.cache_key}.npz"
    assert scene.cache_path.is_file()
    assert not list(scene.cache_path.parent.glob("*.tmp"))   # atomic write left nothing
    for k in ("deposit", "build", "relax", "save", "total"):
        assert scene.timings[k] >= 0
    assert [p.name for p in scene.figures] == ["section.png", "relaxed.png", "relaxed_detail.png"]
    assert all(p.stat().st_size > 10_000 for p in scene.figures)
    relaxed = scene.relaxed_packing()
    np.testing.assert_array_equal(relaxed.x, sim.disks.x)
    json.dumps(scene.summary())


def test_cache_hit_gives_the_identical_scene(prepared):
    case, scene, _, base = prepared
    again = prepare(case)
    assert again.from_cache and "load" in again.timings and "relax" not in again.timings
    assert again.relaxation.as_dict() == scene.relaxation.as_dict()
    assert again.bonds == scene.bonds
    fresh_state = scene.sim.state_dict()
    for name, value in again.sim.state_dict().items():
        np.testing.assert_array_equal(value, fresh_state[name], err_msg=name)
    # both step to bit-identical results (the fresh scene is advanced here, so last test)
    a, b = _step_states(again.sim), _step_states(scene.sim)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_cache_key_change_invalidates(tmp_path, caplog):
    case = tiny_case(tmp_path)
    cache = tmp_path / "cache"
    first = prepare(case, cache_dir=cache)
    # a run setting outside the key: same scene
    same = prepare(tiny_case(tmp_path, **{"run.duration_s": 5.0}), cache_dir=cache)
    assert same.from_cache and same.cache_key == first.cache_key
    # a line's strength enters the key: rebuilt
    changed = tiny_case(tmp_path, **{"lines.floor.sigma_a_n_m": 3.0e4})
    other = prepare(changed, cache_dir=cache)
    assert not other.from_cache and other.cache_key != first.cache_key
    assert len(list(cache.glob("*.npz"))) == 2
    # a file whose stored key differs (e.g. renamed) is not used; an unreadable one is rebuilt
    assert load_scene(first.cache_path, changed, other.cache_key) is None
    first.cache_path.write_bytes(b"not a cache file")
    with caplog.at_level(logging.WARNING, logger="slidesim"):
        rebuilt = prepare(case, cache_dir=cache)
    assert "unreadable scene cache" in caplog.text
    assert not rebuilt.from_cache and prepare(case, cache_dir=cache).from_cache
    no_cache = prepare(case, use_cache=False)
    assert not no_cache.from_cache and no_cache.cache_path is None
    assert PREPARE_FORMAT >= 1


def test_without_equilibration(tmp_path):
    case = tiny_case(tmp_path)
    scene = prepare(case, cache_dir=tmp_path / "c", equilibrate=False)
    assert scene.relaxation.equilibrate is None and scene.relaxation.reached
    assert scene.cache_path.name == f"{scene.cache_key}-unequilibrated.npz"
    assert scene.bonds["disk_disk"] == scene.relaxation.bonds_created_by_kind["disk_disk"]
    again = prepare(case, cache_dir=tmp_path / "c", equilibrate=False)
    assert again.from_cache and again.relaxation.equilibrate is None
    assert not prepare(case, cache_dir=tmp_path / "c").from_cache   # the other scene


def test_not_relaxed_is_cached_and_loud(tmp_path):
    case = tiny_case(tmp_path, **{"run.preparation.relaxation.max_time_s": 0.05})
    with pytest.warns(RelaxationWarning, match="NOT"):
        scene = prepare(case, cache_dir=tmp_path / "c")
    assert not scene.relaxation.reached
    with pytest.warns(RelaxationWarning, match="cached scene .* NOT relaxed"):
        again = prepare(case, cache_dir=tmp_path / "c")
    assert again.from_cache and not again.relaxation.reached


def test_cli(tmp_path):
    data = dict(TINY)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    runner = CliRunner()
    out = tmp_path / "out"
    result = runner.invoke(prepare_command, [str(path), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["ok"] and summary["relaxation"]["reached"] and not summary["from_cache"]
    assert (out / "section.png").is_file() and (out / "relaxed.png").is_file()
    assert json.loads((out / "preparation.json").read_text())["n_disks"] == summary["n_disks"]
    text = runner.invoke(prepare_command, [str(path)])
    assert text.exit_code == 0 and "(from cache)" in text.output and "settle" in text.output
    bad = tmp_path / "bad.yaml"
    bad.write_text("section: {}\n")
    assert runner.invoke(prepare_command, [str(bad)]).exit_code == 2


@pytest.mark.slow
def test_medium_slab_comes_to_rest_with_its_sweep_floor():
    """medium.yaml (6 146 disks) with its floor of sweeps per step: the friction ramp brings
    the slab onto BF without stalling, SR ends at its friction limit (two sweeps a step stall
    at μ_SR ≈ 0.33 with SR at 0.956 of μN', docs/engine.md "Sweeps in quasi-static
    packings"), and the slab is still (max speed ≪ the 0.02 m/s criterion). ≈ 2 min."""
    from pathlib import Path

    from slidesim.case import load_case

    loaded = load_case(Path(__file__).resolve().parents[2] / "cases/jiufengershan/medium.yaml")
    assert loaded.case.solver.min_sweeps >= 40
    scene = prepare(loaded, use_cache=False)
    rel = scene.relaxation
    assert rel.equilibrate.reached
    assert rel.cemented_at_mu_s == {}
    assert rel.mobilisation["equilibrate"]["SR"] > 0.98
    assert rel.equilibrate.max_velocity_m_s < 1e-3


# ------------------------------------------------------------------ issue 18: hostile inputs
@pytest.mark.parametrize("how", ["empty", "truncated", "garbage", "flipped"])
def test_a_damaged_cache_entry_is_rebuilt(prepared, tmp_path, how, caplog):
    """Defect 9: a truncated cache gave a BadZipFile traceback, an empty one EOFError
    (click's "Aborted!"), although the docs said a bad entry is rebuilt."""
    case, scene, _, base = prepared
    cache = tmp_path / "cache"
    cache.mkdir()
    entry = cache / scene.cache_path.name
    data = scene.cache_path.read_bytes()
    middle = len(data) // 2
    entry.write_bytes({"empty": b"", "truncated": data[:middle], "garbage": b"\x01\x02" * 500,
                       "flipped": data[:middle] + bytes([data[middle] ^ 0xFF])
                       + data[middle + 1:]}[how])
    with caplog.at_level(logging.WARNING, logger="slidesim"):
        rebuilt = prepare(case, cache_dir=cache)
    assert re.search("unreadable scene cache .* rebuilding", caplog.text)
    assert not rebuilt.from_cache
    assert prepare(case, cache_dir=cache).from_cache  # and the rebuilt entry is good
    # the same scene as the first preparation's (read from its cache: `prepared`'s own sim
    # has been stepped by an earlier test)
    np.testing.assert_array_equal(rebuilt.sim.disks.x, prepare(case).sim.disks.x)


def test_an_unwritable_cache_is_refused_before_the_deposit(tmp_path):
    """Defect 7: the preparation ran to its end, then failed to write the cache."""
    from slidesim.errors import InputError

    case = tiny_case(tmp_path)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    stages = []
    with pytest.raises(InputError, match="scene cache folder .* cannot be written"):
        prepare(case, cache_dir=blocker / "cache", progress=lambda s, i: stages.append(s))
    assert "deposit" not in stages


def test_a_busy_cache_entry_is_waited_for(prepared, tmp_path):
    """One builder per cache entry: a second preparation waits on the entry's lock, then
    loads what the first wrote instead of building it again."""
    import threading

    from filelock import FileLock

    case, scene, _, base = prepared
    cache = tmp_path / "cache"
    cache.mkdir()
    entry = cache / scene.cache_path.name
    lock = FileLock(entry.with_name(entry.name + ".lock"))
    lock.acquire()
    waited = threading.Event()
    result = {}

    def second():
        result["scene"] = prepare(case, cache_dir=cache, progress=lambda s, i: waited.set()
                                  if i.get("waiting") else None)

    worker = threading.Thread(target=second)
    worker.start()
    assert waited.wait(timeout=60)
    entry.write_bytes(scene.cache_path.read_bytes())  # the first builder finishes
    lock.release()
    worker.join(timeout=120)
    assert result["scene"].from_cache


def test_cli_not_relaxed_exits_3_naming_the_criterion(tmp_path):
    """Defect 15: `prepare` exited 1 for a slope that did not relax, as for a divergence."""
    data = json.loads(json.dumps(TINY))
    data["run"]["preparation"]["relaxation"]["max_time_s"] = 0.05
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    result = CliRunner().invoke(prepare_command, [str(path), "--json", "--out",
                                                  str(tmp_path / "out")])
    assert result.exit_code == 3, result.output
    summary = json.loads(result.stdout)
    assert summary["ok"] is False and "max_time_s = 0.05" in summary["error"]
    assert (tmp_path / "out" / "preparation.json").is_file()  # the numbers stay inspectable
