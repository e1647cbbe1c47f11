"""The trigger registry: the run installs, times and steps every registered trigger through one
loop, so a trigger registered here (and nowhere in the run's code) takes part in a whole run."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from slidesim.case import load_case
from slidesim.loads import triggers
from slidesim.loads.base import OutputMask, Trigger

TINY_CASE = Path(__file__).resolve().parents[1] / "io" / "data" / "tiny_case.yaml"


def test_the_registry_holds_the_case_triggers_in_installation_order():
    from slidesim.case import TriggersSpec

    assert list(triggers.TRIGGERS) == ["water_table", "seismic", "erosion"]
    assert all(name == trigger.name for name, trigger in triggers.TRIGGERS.items())
    assert set(triggers.TRIGGERS) == set(TriggersSpec.model_fields)  # one spec, one trigger


def test_end_time_and_longest_step_come_from_the_active_triggers():
    loaded = load_case(TINY_CASE)
    case = loaded.case
    assert [t.name for t, _ in triggers.active(case)] == ["water_table"]
    assert triggers.end_time(case, loaded.section) == pytest.approx(2.0 / 4.0)  # height / rate
    assert triggers.longest_step(case, 1e-3, 2e-2) == 2e-2      # the water table sets no bound


def test_a_registered_trigger_checks_its_spec_with_the_rest_of_the_case(monkeypatch):
    """The case loader asks every trigger the case uses for its problems (the case layer
    names no trigger) and reports them with the others, path and fix included."""
    from slidesim.case import CaseError

    class Picky(Trigger):
        name = "picky"

        def spec(self, case):
            return SimpleNamespace(line="NOPE")

        def check(self, case, section, spec):
            assert section is not None and "SR" in case.line_roles
            return [("triggers.picky.line", f"unknown line {spec.line!r}", "use SR")]

    monkeypatch.setitem(triggers.TRIGGERS, "picky", Picky())
    with pytest.raises(CaseError) as raised:
        load_case(TINY_CASE)
    (problem,) = raised.value.problems
    assert (problem.path, problem.message, problem.fix) == (
        "triggers.picky.line", "unknown line 'NOPE'", "use SR")


class Push:
    """A load: a constant force on every disk; counts its calls."""

    def __init__(self, force):
        self.force = np.asarray(force, float)
        self.calls = 0

    def apply(self, sim, t, force, torque):
        self.calls += 1
        force += self.force[None, :]


PUSHED = OutputMask("pushed", frames="1 where the dummy trigger pushes the disk.",
                    series="Disks the dummy trigger pushes.")


class DummyTrigger(Trigger):
    """A test-only trigger: active in every case (the schema has no key for it), a load and a
    hook, finished at 0.8 s, a bound on adaptive steps, a mask of its own (``pushed``: the
    first ten disks) and a share of an existing one (every other disk counts as weakened)."""

    name = "dummy"
    masks = (PUSHED,)

    def __init__(self):
        self.hook_calls = 0
        self.loads: list[Push] = []

    def spec(self, case):
        return SimpleNamespace(force_n=(1.0, 0.0), end_s=0.8)

    def install(self, case, section, spec, sim, start_time, installed):
        load = Push(spec.force_n)
        sim.add_load(load)
        self.loads.append(load)

        def hook(sim):
            self.hook_calls += 1

        installed.hooks.append(hook)
        return load

    def end_time(self, case, section, spec):
        return spec.end_s

    def longest_step(self, case, spec):
        return 7e-3

    def output_masks(self, installed, sim):
        assert installed is self.loads[-1]  # what install returned
        return {"weakened": np.arange(sim.disks.n) % 2 == 0, "pushed": np.arange(sim.disks.n) < 10}


def test_a_registered_trigger_is_installed_and_run_by_the_same_loop(tmp_path, monkeypatch):
    pytest.importorskip("slidesim.scene.prepare")
    from slidesim.io.hdf5 import read_result
    from slidesim.run import run_case, settings_from_case, time_step_control

    dummy = DummyTrigger()
    monkeypatch.setitem(triggers.TRIGGERS, dummy.name, dummy)
    loaded = load_case(TINY_CASE)
    case = loaded.case
    assert [t.name for t, _ in triggers.active(case)] == ["water_table", "dummy"]
    assert settings_from_case(loaded).trigger_end_s == pytest.approx(0.8)  # after the water's
    case.solver.adaptive = SimpleNamespace(dt_max_s=2e-2, displacement_fraction=0.05)
    assert time_step_control(case).dt_max == pytest.approx(7e-3)
    case.solver.adaptive = None

    result = run_case(loaded, tmp_path / "out", until=0.1, vtk=False, progress=False,
                      figures=False, cache_dir=tmp_path / "cache")
    assert result.status == "until"

    n_steps = result.summary["n_steps"]
    assert n_steps > 0 and dummy.hook_calls == n_steps  # the hook before every step
    assert len(dummy.loads) == 1 and dummy.loads[0].calls >= n_steps  # the load in every step
    res = read_result(result.result_path)  # its mask in the outputs, OR-ed with the lines'
    every_other = np.arange(len(res["disks/radius"])) % 2 == 0
    assert np.all(res["frames/weakened"][:, every_other] == 1)
    np.testing.assert_array_equal(res["frames/weakened"][0], every_other)  # none slipped yet
    assert np.all(res["series/n_weakened"] >= every_other.sum())
    pushed = np.arange(len(res["disks/radius"])) < 10  # its own mask: declared only in the
    np.testing.assert_array_equal(res["frames/pushed"][-1], pushed)  # trigger, no edit in io/
    assert np.all(res["series/n_pushed"] == 10)
    with h5py.File(result.result_path) as f:
        assert f["frames/pushed"].attrs["description"] == PUSHED.frames
        assert f["series/n_pushed"].attrs["units"] == "1"
        assert f["series/n_pushed"].attrs["description"] == PUSHED.series


def test_a_trigger_s_mask_reaches_the_output_registry_without_an_edit_in_io(monkeypatch):
    """The registry of result.h5 (and so docs/outputs.md, the writer's checks, the tables and
    the VTK point data) takes the masks from the triggers: registering one is enough."""
    from slidesim.io import result_layout

    assert "frames/pushed" not in [f.path for f in result_layout.fields()]
    monkeypatch.setitem(triggers.TRIGGERS, "dummy", DummyTrigger())
    assert triggers.output_mask_names() == ("submerged", "pushed", "weakened")
    paths = [f.path for f in result_layout.fields()]
    assert paths.index("frames/pushed") == paths.index("frames/submerged") + 1
    assert paths.index("series/n_pushed") == paths.index("series/n_submerged") + 1
    spec = result_layout.field_for("frames/pushed")
    assert (spec.units, spec.shape, spec.description) == ("1", "(f, n)", PUSHED.frames)
    assert "`series/n_pushed` | 1 | (s,) | Disks the dummy trigger pushes." in \
        result_layout.registry_markdown()
    io_sources = Path(result_layout.__file__).parent.glob("*.py")
    assert not any("pushed" in path.read_text(encoding="utf-8") for path in io_sources)
