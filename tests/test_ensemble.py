"""``slidesim ensemble``: the --vary spec and its errors, the member cases, tiny ensembles in
this process and on a two-worker LocalCluster, resuming, and the interval of the mean."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from slidesim.case import CaseError, load_case
from slidesim.cli_ensemble import ensemble_command
from slidesim.cluster import TaskFailure, require_dask, run_tasks
from slidesim.ensemble_spec import build_ensemble, check_key, parse_vary
from slidesim.ensemble_table import FIGURES, mean_interval, summary_text
from slidesim.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "io" / "data" / "tiny_case.yaml"  # the runner's tiny case (tests/io)
QUICK = ROOT / "cases" / "jiufengershan" / "quick.yaml"
VARY = ["solver.tolerance=1e-3,2e-3"]


@pytest.fixture(scope="module")
def short_case(tmp_path_factory) -> Path:
    """The tiny case (about 35 disks), run for 0.1 s of simulated time only."""
    data = yaml.safe_load(TINY.read_text())
    data["run"]["duration_s"] = 0.1
    path = tmp_path_factory.mktemp("case") / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _invoke(case: Path, out: Path, *extra: str, vary=VARY, seeds: int = 2, cache: Path | None = None):
    args = [str(case), *(a for v in vary for a in ("--vary", v)), "--seeds", str(seeds),
            "--out", str(out), "--json", "--no-figures", *extra]
    if cache is not None:
        args += ["--cache-dir", str(cache)]
    return CliRunner().invoke(ensemble_command, args)


def _report(result) -> dict:
    return json.loads(result.stdout.strip().splitlines()[-1])


def _rows(out: Path) -> list[dict]:
    with open(out / "ensemble.csv", newline="") as f:
        return list(csv.DictReader(f))


# ------------------------------------------------------------------------------ --vary spec
def test_parse_vary_reads_values_like_a_case_file():
    v = parse_vary("solver.dt_s=5e-3, 2.5e-3")
    assert v.key == "solver.dt_s" and v.values == (5e-3, 2.5e-3)
    lists = parse_vary("triggers.water_table.schedule=[[0, 0], [1, 2]],[[0, 0], [2, 2]]")
    assert lists.values == ([[0, 0], [1, 2]], [[0, 0], [2, 2]])
    assert parse_vary("run.seed=1,2").values == (1, 2)


@pytest.mark.parametrize("text, words", [
    ("solver.dt_s", "KEY=V1,V2"),
    ("=1,2", "KEY=V1,V2"),
    ("solver.dt_s=", "no values"),
    ("solver.dt_s=1e-3,,2e-3", "empty value"),
    ("solver.dt_s=1e-3,1e-3", "twice"),
    ("solver.dt_s=[1,", "cannot read"),
])
def test_bad_vary_texts_are_named(text, words):
    with pytest.raises(InputError, match="--vary") as err:
        parse_vary(text)
    assert words in str(err.value)


@pytest.mark.parametrize("key, words", [
    ("solver.dt", ["unknown key 'dt' in solver", "did you mean 'dt_s'"]),
    ("materials.L1.grains.d_min_m", ["no 'L1' in materials", "rock"]),
    ("solver.dt_s.x", ["solver.dt_s is a value"]),
    ("section.lines.7.points", ["list of 3 item(s)"]),
    ("solver..dt_s", ["empty part"]),
    ("colour", ["unknown key 'colour' in the case"]),
])
def test_unknown_keys_are_named_with_what_is_known(key, words):
    data = yaml.safe_load(TINY.read_text())
    with pytest.raises(InputError) as err:
        check_key(data, key)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_known_keys_pass():
    data = yaml.safe_load(TINY.read_text())
    for key in ("solver.dt_s", "materials.rock.grains.d_min_m", "run.seed", "lines.SR.mu_s",
                "run.preparation.deposition.seed", "section.lines.0.points",
                "solver.adaptive.dt_max_s", "lines.HS.mu_s"):  # HS: in the section only
        check_key(data, key)


def test_a_new_entry_must_be_a_name_the_case_knows():
    ens = build_ensemble(TINY, ["lines.HS.mu_s=0.2"], 1)
    assert ens.member_data(ens.members[0])["lines"]["HS"] == {"mu_s": 0.2}
    with pytest.raises(CaseError) as err:
        build_ensemble(TINY, ["lines.XX.mu_s=0.2"], 1)
    assert err.value.problems[0].path == "lines.XX"
    assert "member c0-s0" in err.value.problems[0].message


def test_seeds_below_one_and_a_key_given_twice_are_refused():
    with pytest.raises(InputError, match="at least 1 seed"):
        build_ensemble(TINY, VARY, 0)
    with pytest.raises(InputError, match="given twice"):
        build_ensemble(TINY, VARY + ["solver.tolerance=5e-3"], 1)


def test_a_bad_value_names_the_member_and_the_key(tmp_path):
    with pytest.raises(CaseError) as err:
        build_ensemble(TINY, ["solver.tolerance=1e-3,-1"], 2)
    problems = err.value.problems
    assert [p.path for p in problems] == ["solver.tolerance", "solver.tolerance"]
    assert "member c1-s0 (solver.tolerance = -1, seed 2)" in problems[0].message
    assert "member c1-s1" in problems[1].message
    # the command: exit 2, JSON naming the member and the key, nothing written
    out = tmp_path / "ens"
    result = _invoke(TINY, out, vary=["solver.tolerance=1e-3,-1"])
    assert result.exit_code == 2, result.output
    report = _report(result)
    assert report["ok"] is False and report["errors"][0]["path"] == "solver.tolerance"
    assert "c1-s0" in report["errors"][0]["message"]
    assert not out.exists()
    for args, words in ((["--seeds", "0"], "at least 1 seed"), (["--vary", "solver.dt"], "KEY=")):
        bad = CliRunner().invoke(ensemble_command, [str(TINY), *args, "--out", str(out), "--json"])
        assert bad.exit_code == 2 and words in _report(bad)["error"]


def test_a_scheduler_that_is_not_an_address_exits_2(tmp_path):
    result = _invoke(TINY, tmp_path / "ens", "--scheduler", "nonsense", vary=[], seeds=1)
    assert result.exit_code == 2, result.output
    assert "dask scheduler" in _report(result)["error"]


# ----------------------------------------------------------------------------- member cases
def test_members_are_the_product_of_values_and_seeds():
    ens = build_ensemble(TINY, ["solver.tolerance=1e-3,2e-3", "materials.rock.mu_s=0.5,0.6"], 2)
    assert [m.id for m in ens.members][:3] == ["c0-s0", "c0-s1", "c1-s0"]
    assert len(ens.members) == 8
    assert [(m.values["solver.tolerance"], m.values["materials.rock.mu_s"], m.seed)
            for m in ens.members[:4]] == [(1e-3, 0.5, 2), (1e-3, 0.5, 3), (1e-3, 0.6, 2),
                                          (1e-3, 0.6, 3)]
    member = ens.members[3]
    data = ens.member_data(member)
    assert data["solver"]["tolerance"] == 1e-3 and data["materials"]["rock"]["mu_s"] == 0.6
    assert data["run"]["seed"] == 3 and data["run"]["preparation"]["deposition"]["seed"] == 3
    assert data["solver"]["max_sweeps"] == 100  # the rest is the case's
    # the member's case file reads back as the same case
    text = ens.member_text(member)
    assert text.startswith("# member c1-s1") and yaml.safe_load(text) == data


def test_seed_rules(tmp_path):
    data = yaml.safe_load(TINY.read_text())
    data["run"]["seed"] = 5
    data["run"]["preparation"]["deposition"]["seed"] = 40
    path = tmp_path / "seeds.yaml"
    path.write_text(yaml.safe_dump(data))
    own = build_ensemble(path, [], 2)  # seed 0 is the case itself; both seeds step together
    assert [(m.seed, m.deposition_seed) for m in own.members] == [(5, 40), (6, 41)]
    varied = build_ensemble(path, ["run.seed=10,20"], 2)  # run.seed sets the deposition seed
    assert [(m.seed, m.deposition_seed) for m in varied.members] == [(10, 10), (11, 11),
                                                                      (20, 20), (21, 21)]
    both = build_ensemble(path, ["run.preparation.deposition.seed=7"], 1)
    assert [(m.seed, m.deposition_seed) for m in both.members] == [(5, 7)]


def test_member_paths_are_absolute():
    ens = build_ensemble(QUICK, ["solver.max_sweeps=500"], 1)
    section = Path(ens.member_data(ens.members[0])["section"]["file"])
    assert section.is_absolute() and section.is_file()


# ------------------------------------------------------------------------- interval of mean
def test_interval_of_the_mean_by_hand():
    # x = 1, 2, 3, 4: mean 2.5, s² = (2.25 + 0.25 + 0.25 + 2.25) / 3 = 5/3,
    # t_{0.975, 3} = 3.182446305 (Student's t table), half width t s / √4
    r = mean_interval([1.0, 2.0, 3.0, 4.0])
    half = 3.182446305 * math.sqrt(5 / 3) / 2
    assert r["n"] == 4 and r["mean"] == 2.5
    assert r["std"] == pytest.approx(math.sqrt(5 / 3), rel=1e-12)
    assert r["ci95_half_width"] == pytest.approx(half, rel=1e-8)
    assert (r["ci95_low"], r["ci95_high"]) == pytest.approx((2.5 - half, 2.5 + half), rel=1e-8)
    # two values 10, 12: s = √2, t_{0.975, 1} = 12.70620474
    two = mean_interval([10.0, 12.0])
    assert two["ci95_half_width"] == pytest.approx(12.70620474 * math.sqrt(2) / math.sqrt(2),
                                                   rel=1e-8)
    one = mean_interval([7.0])
    assert (one["n"], one["mean"], one["std"], one["ci95_low"]) == (1, 7.0, None, None)
    assert mean_interval([])["mean"] is None


# --------------------------------------------------------------------------- cluster module
def _square_or_fail(x):
    if x < 0:
        raise ValueError(f"negative {x}")
    return x * x


def test_run_tasks_captures_failures_or_raises():
    got = {}
    label = run_tasks(_square_or_fail, [("a", (3,)), ("b", (-1,))], got.__setitem__,
                      scheduler="synchronous", capture=True)
    assert label == "synchronous" and got["a"] == 9
    assert got["b"] == TaskFailure("ValueError: negative -1")
    with pytest.raises(ValueError, match="negative"):
        run_tasks(_square_or_fail, [("b", (-1,))], got.__setitem__, scheduler="synchronous")


def test_missing_dask_is_named(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r"ensembles run on Dask.*slidesim\[dask\]"):
        require_dask("ensembles")


# ------------------------------------------------------------------- tiny ensembles, resume
@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def synchronous(short_case, cache, tmp_path_factory):
    """2 tolerances × 2 seeds of the short tiny case, in this process."""
    out = tmp_path_factory.mktemp("ens") / "sync"
    result = _invoke(short_case, out, "--scheduler", "synchronous", cache=cache)
    assert result.exit_code == 0, result.output
    return out, _report(result)


def test_synchronous_ensemble_writes_members_and_tables(synchronous):
    out, report = synchronous
    assert (report["n_members"], report["computed"], report["failed"]) == (4, 4, 0)
    rows = _rows(out)
    assert [r["member"] for r in rows] == ["c0-s0", "c0-s1", "c1-s0", "c1-s1"]
    assert [r["seed"] for r in rows] == ["2", "3", "2", "3"]
    for r in rows:
        member = out / "members" / r["member"]
        case = load_case(member / "case.yaml").case
        assert case.solver.tolerance == float(r["solver.tolerance"])
        assert case.run.seed == int(r["seed"]) == case.run.preparation.deposition.seed
        summary = json.loads((member / "summary.json").read_text())
        assert r["status"] == summary["status"] and int(r["n_steps"]) == summary["n_steps"] > 0
        assert float(r["max_velocity_mps"]) == summary["max_velocity_mps"]
        assert (member / "result.h5").is_file() and not (member / "vtk").exists()
    # different seeds give different piles
    assert rows[0]["max_velocity_mps"] != rows[1]["max_velocity_mps"]
    # the summary: per tolerance, the statistics of the two seeds' rows
    summary = json.loads((out / "ensemble_summary.json").read_text())
    combos = summary["combinations"]
    assert [c["values"] for c in combos] == [{"solver.tolerance": 1e-3},
                                             {"solver.tolerance": 2e-3}]
    for c, group in zip(combos, (rows[:2], rows[2:])):
        for key, _ in FIGURES:
            values = [float(r[key]) for r in group if r[key] != ""]
            assert c["figures"][key]["n"] == len(values)
            if values:
                assert c["figures"][key]["mean"] == pytest.approx(sum(values) / len(values))
    assert report["combinations"] == combos
    with open(out / "ensemble_summary.csv", newline="") as f:
        long = list(csv.DictReader(f))
    assert len(long) == 2 * len(FIGURES) and long[0]["figure"] == FIGURES[0][0]
    text = summary_text(combos)
    assert "combination 1: solver.tolerance = 0.002" in text and "max_velocity_mps" in text


def test_rerun_skips_and_a_deleted_summary_reruns_only_that_member(synchronous, short_case, cache):
    out, _ = synchronous
    before = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("members/*/result.h5")}
    again = _invoke(short_case, out, "--scheduler", "synchronous", cache=cache)
    assert again.exit_code == 0 and _report(again)["skipped"] == 4
    old = json.loads((out / "members" / "c1-s1" / "summary.json").read_text())
    (out / "members" / "c1-s1" / "summary.json").unlink()  # as if killed before it was written
    assert [r["status"] for r in _rows(out)][3] == "duration"  # the table is from before
    resumed = _invoke(short_case, out, "--scheduler", "synchronous", cache=cache)
    assert resumed.exit_code == 0, resumed.output
    assert (_report(resumed)["computed"], _report(resumed)["skipped"]) == (1, 3)
    after = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("members/*/result.h5")}
    assert [k for k in before if before[k] != after[k]] == ["c1-s1"]
    new = json.loads((out / "members" / "c1-s1" / "summary.json").read_text())
    assert new["max_velocity_mps"] == old["max_velocity_mps"] and new["n_steps"] == old["n_steps"]
    assert _rows(out)[3]["status"] == "duration"
    # killed before its first checkpoint too: that member starts again, the others stay
    first = out / "members" / "c0-s0"
    old = json.loads((first / "summary.json").read_text())
    (first / "summary.json").unlink()
    (first / "checkpoint.npz").unlink()
    before = after
    restarted = _invoke(short_case, out, "--scheduler", "synchronous", cache=cache)
    assert (_report(restarted)["computed"], _report(restarted)["skipped"]) == (1, 3)
    after = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("members/*/result.h5")}
    assert [k for k in before if before[k] != after[k]] == ["c0-s0"]
    new = json.loads((first / "summary.json").read_text())
    assert new["max_velocity_mps"] == old["max_velocity_mps"] and new["n_steps"] == old["n_steps"]


@pytest.mark.parametrize("vary, seeds", [(VARY, 3), (["solver.tolerance=1e-3,3e-3"], 2)])
def test_another_ensemble_into_the_same_folder_is_refused(synchronous, short_case, cache, vary,
                                                          seeds):
    out, _ = synchronous
    result = _invoke(short_case, out, vary=vary, seeds=seeds, cache=cache)
    assert result.exit_code == 2, result.output
    error = _report(result)["error"]
    assert "holds another ensemble" in error
    assert ("--seeds" if seeds == 3 else "the --vary values") in error


@pytest.mark.cluster
def test_two_worker_local_cluster_gives_the_same_members(synchronous, short_case, cache, tmp_path):
    """A real LocalCluster (2 worker processes): the same figures as in this process."""
    reference, _ = synchronous
    out = tmp_path / "cluster"
    result = _invoke(short_case, out, "--workers", "2", vary=["solver.tolerance=1e-3"],
                     cache=cache)
    assert result.exit_code == 0, result.output
    report = _report(result)
    assert report["computed"] == 2 and "LocalCluster(2 workers" in report["scheduler"]
    mine, theirs = _rows(out), _rows(reference)[:2]
    for a, b in zip(mine, theirs):
        assert (a["member"], a["seed"]) == (b["member"], b["seed"])
        for key in ("max_velocity_mps", "runout_com_m", "n_steps", "max_overlap_m"):
            assert a[key] == b[key]
