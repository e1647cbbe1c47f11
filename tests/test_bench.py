"""The benchmark library and the ``bench`` command, at tiny sizes."""

import json

import numpy as np
from click.testing import CliRunner

from slidesim import bench
from slidesim.cli_bench import bench_command


def test_bench_size_reports_phases_and_throughput():
    res = bench.bench_size(150, steps=3, settle_steps=5)
    assert res.n_disks == 150 and res.steps == 3
    assert res.step_ms > 0 and res.solve_ms > 0 and res.detect_ms > 0
    assert abs(res.detect_ms + res.solve_ms + res.other_ms - res.step_ms) < 1e-6
    assert res.sweeps_per_step >= 2 and res.updates_per_s > 0
    assert res.n_active > 0


def test_timed_step_matches_simulation_step():
    a = bench.bench_pile(80, settle_steps=3)
    b = bench.bench_pile(80, settle_steps=3)
    timers = {}
    for _ in range(3):
        bench.timed_step(a, timers)
        b.step()
    assert np.array_equal(a.disks.x, b.disks.x)
    assert a.contact_updates == b.contact_updates
    assert set(timers) == {"detect", "solve", "other"}
    # the timed step is the step: the energy ledger too (a copy of the phases had dropped it)
    assert a.stats == b.stats and a.stats.load_work != 0.0
    assert a.load_work == b.load_work


def test_accuracy_tighter_is_closer_to_reference():
    results, ref = bench.accuracy(80, tolerances=(1e-2, 1e-4), steps=2, settle_steps=50)
    assert ref.tolerance == 1e-6 and ref.floor_error_reference == 0.0
    loose, tight = results
    assert tight.sweeps_per_step >= loose.sweeps_per_step
    assert tight.floor_error_reference <= loose.floor_error_reference + 1e-12
    assert all(np.isfinite(r.force_error_reference) for r in results)
    assert all(np.isfinite(r.floor_error_weight) for r in results)


def test_bench_command_json():
    result = CliRunner().invoke(bench_command, ["--json", "--sizes", "60,120", "--steps", "2",
                                                "--accuracy-size", "60", "--solvers-size", "60",
                                                "--method", "coloured_gauss_seidel"])
    assert result.exit_code == 0, result.output
    line = [s for s in result.output.splitlines() if s.startswith("{")][-1]  # warnings aside
    out = json.loads(line)
    assert [r["n_disks"] for r in out["sizes"]] == [60, 120]
    assert len(out["accuracy"]["tolerances"]) == 3
    assert out["machine"]["cpus"] >= 1
    assert {r["method"] for r in out["sizes"]} == {"coloured_gauss_seidel"}
    points = out["solvers"]["points"]
    assert {p["method"] for p in points} == set(bench.SOLVERS)
    assert all(p["floor_error_reference"] >= 0 and p["sweeps_per_step"] >= 1 for p in points)


def test_solver_comparison_errors_shrink_with_the_tolerance():
    """Every solver meets the same laws: at a tighter velocity tolerance its floor load is
    closer to the reference (allowing 1e-6 of the weight for the pile's slow motion)."""
    points, ref = bench.solver_comparison(100, tolerances=(1e-2, 1e-5), steps=2)
    assert ref.method == "gauss_seidel" and ref.floor_error_reference == 0.0
    for variant in bench.SOLVERS:
        loose, tight = [p for p in points if p.method == variant]
        assert tight.floor_error_reference <= loose.floor_error_reference + 1e-6, variant
        assert tight.floor_error_reference < 1e-2, variant


def test_bench_command_rejects_bad_sizes():
    result = CliRunner().invoke(bench_command, ["--sizes", "a,b"])
    assert result.exit_code == 2
