"""Round trip of the calibration table: target (φ*_P, c) → `calibrate` → biaxial series → φ*_P, c.

``python benchmarks/calibration_round_trip.py [--table PATH] [--targets 30:10e3,38:30e3]
[--seeds 4,5,6] [--out calibration/results/round_trip]``

For each target the table's inverse look-up (``slidesim calibrate --phi-peak X --cohesion C
--json``, :func:`slidesim.calibration.calibrate`) gives (μ_s, μ_r, σ_a). Then the biaxial series
runs at those parameters with the protocol the table was measured with, as the sweep runs a
point (:func:`slidesim.calibration.run_point`: one series per seed, a Mohr–Coulomb envelope per
series, the mean over the seeds with Student's-t 95 % half-widths). The protocol and pressures
are read from the table's rows. A row without ``protocol.membrane`` predates that field and was
run with the column membrane, so ``membrane: column`` is set for it explicitly.

``--seeds`` replaces the table's seeds by others. The output then says so (``seeds_changed``);
the round trip at the table's protocol is the run without it.

Per target it writes: the target, the chosen parameters and the table's prediction there, the
measured φ*_P and c with their 95 % half-widths, the errors (° and %) against the issue's
budget (1°, 10 % of c; 5 kN/m, the look-up's floor, only for a target c = 0), and the CPU time.
At the table's own seeds it also gives the paired error per seed: each seed's measured value
against the table's values of that seed interpolated at the same parameters (the same samples
on both sides), with its mean and 95 % half-width over the seeds. An interval that excludes 0 is
an interpolation error of the table, not seed scatter. The JSON
(``OUT.json``) is rewritten after every target. A rerun skips the targets already in it with the
same protocol (a failed one too, unless ``--retry-failed``), so an interrupted run loses only
the target in flight. The markdown table goes to
``OUT.md``. Run one at a time, outside CI (a few minutes of CPU per target).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "calibration" / "results" / "round_trip"
# spread over what the bundled table reaches (φ*_P ≈ 15–44°, c ≈ 0–46 kN/m), every one matched
# by the look-up (misfit ≈ 0), none on a grid node
DEFAULT_TARGETS = "18:10e3,22:30e3,26:20e3,30:10e3,34:20e3,38:30e3,42:40e3"
PHI_BUDGET_DEG = 1.0          # issue 16: φ*_P within 1°
COHESION_BUDGET = 0.10        # and c within 10 %
COHESION_FLOOR_PA = 5e3       # the look-up's floor, used only for a target c = 0
QUANTITIES = ("phi_peak_deg", "cohesion_pa")


def cohesion_budget(c: float) -> float:
    """The issue's 10 % of the target c, N/m; the look-up's 5 kN/m floor only for c = 0."""
    return COHESION_BUDGET * abs(c) if c > 0 else COHESION_FLOOR_PA


def parse_targets(text: str) -> list[tuple[float, float]]:
    """``"PHI:C,PHI:C"`` (degrees, N/m) → [(φ*_P, c), ...]."""
    out = []
    for item in text.split(","):
        phi, c = item.split(":")
        out.append((float(phi), float(c)))
    return out


def table_protocol(table: dict, model_rows: list[dict]) -> tuple[dict, list[float]]:
    """The protocol (as stored, with the implicit column membrane made explicit) and the
    pressures of the rows the look-up uses."""
    row = model_rows[0]
    protocol = dict(row["protocol"])
    protocol.setdefault("membrane", "column")  # rows before protocol.membrane used the column
    return protocol, [float(p) for p in row["pressures_pa"]]


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write_json(path: Path, data: dict) -> None:
    from slidesim.io.atomic import write_text
    from slidesim.io.finite_json import finite

    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(finite(data), indent=1, allow_nan=False))


def round_trip(table: dict, phi: float, c: float, protocol: dict, pressures) -> dict:
    """One target: the look-up, then the table's biaxial series at its answer."""
    from slidesim.calibration import CalibrationWarning, Protocol, calibrate, run_point

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CalibrationWarning)  # kept in the result's warnings
        answer = calibrate(table, phi, c)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    row = run_point(answer.parameters, pressures, Protocol(**protocol))
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    out = {"target": {"phi_peak_deg": phi, "cohesion_pa": c},
           "parameters": answer.parameters,
           "predicted": {q: answer.predicted[q] for q in ("phi_peak_deg", "cohesion_pa")},
           "lookup_misfit": answer.misfit, "lookup_matched": answer.matched,
           "lookup_warnings": answer.warnings,
           "cpu_time_s": cpu, "wall_time_s": wall,
           "cpu_time_per_series_s": cpu / len(protocol["seeds"])}
    if "failed" in row:
        out["failed"] = row["failed"]
        return out
    tol_c = cohesion_budget(c)
    err_phi = row["phi_peak_deg"] - phi
    err_c = row["cohesion_pa"] - c
    out.update(
        measured={"phi_peak_deg": row["phi_peak_deg"], "cohesion_pa": row["cohesion_pa"],
                  "phi_res_deg": row["phi_res_deg"]},
        ci95={"phi_peak_deg": row["errors"]["phi_peak_deg"],
              "cohesion_pa": row["errors"]["cohesion_pa"]},
        error_kind=row["error_kind"],
        per_seed={q: row["per_seed"][q] for q in ("phi_peak_deg", "cohesion_pa")},
        error={"phi_peak_deg": err_phi, "cohesion_pa": err_c,
               "cohesion_pct": 100.0 * err_c / c if c else None},
        budget={"phi_peak_deg": PHI_BUDGET_DEG, "cohesion_pa": tol_c},
        within_budget={"phi_peak_deg": abs(err_phi) <= PHI_BUDGET_DEG,
                       "cohesion_pa": abs(err_c) <= tol_c},
        nonconverged_steps=row["nonconverged_steps"], n_steps=row["n_steps"],
        inertial_number_max=row["inertial_number_max"], warnings=row["warnings"])
    return out


def paired_errors(table: dict, rows: list[dict], r: dict) -> dict:
    """Per seed: measured − the table's value of the same seed, interpolated (multilinearly, as
    the look-up interpolates the means) at the chosen parameters; mean and 95 % half-width
    (Student's t) over the seeds. Meaningful only at the table's seeds (same samples)."""
    import numpy as np
    from scipy import stats

    from slidesim.calibration_table import _model

    x = np.array([[r["parameters"][p] for p in ("mu_s", "mu_r", "sigma_a_pa")]])
    out = {}
    for q in QUANTITIES:
        n = len(rows[0]["per_seed"][q])
        predicted = []
        for k in range(n):  # a table of seed k's values
            seed_table = {**table, "points": [{**row, q: row["per_seed"][q][k]} for row in rows]}
            predicted.append(float(_model(seed_table, [q]).predict(q, x)[0]))
        diff = np.array(r["per_seed"][q]) - np.array(predicted)
        half = float(stats.t.ppf(0.975, n - 1) * diff.std(ddof=1) / np.sqrt(n))
        out[q] = {"predicted_per_seed": predicted, "error_per_seed": diff.tolist(),
                  "mean": float(diff.mean()), "ci95": half}
    return out


def markdown(result: dict) -> str:
    proto = result["protocol"]
    lines = [
        f"Round trip of `{result['table']}` ({result['n_table_points']} points): "
        f"{proto['n_disks']} disks, seeds {proto['seeds']}"
        + (" (**not the table's seeds**: `--seeds`)" if result["seeds_changed"] else "")
        + f", pressures {', '.join(f'{p / 1e6:g}' for p in result['pressures_pa'])} MN/m, "
        f"Δt {proto['dt_s']:g} s at 1 MN/m, tolerance {proto['tolerance']:g}, "
        f"{proto['membrane']} membrane. Measured values: mean ± 95 % half-width over the seeds.",
        "",
        ("| target φ*_P (°) | target c (kN/m) | μ_s | μ_r | σ_a (kN/m) | φ*_P (°) | c (kN/m) "
         "| error φ*_P (°) | error c (kN/m, %) | within 1° / 10 % | CPU (s) |"),
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in result["targets"]:
        t, p = r["target"], r["parameters"]
        head = (f"| {t['phi_peak_deg']:g} | {t['cohesion_pa'] / 1e3:g} | {p['mu_s']:.3f} "
                f"| {p['mu_r']:.3f} | {p['sigma_a_pa'] / 1e3:.1f} ")
        if "failed" in r:
            lines.append(head + f"| failed: {r['failed']} | | | | | {r['cpu_time_s']:.0f} |")
            continue
        m, ci, e, ok = r["measured"], r["ci95"], r["error"], r["within_budget"]
        pct = f", {e['cohesion_pct']:+.0f} %" if e["cohesion_pct"] is not None else ""
        lines.append(
            head + f"| {m['phi_peak_deg']:.1f} ± {ci['phi_peak_deg']:.1f} "
            f"| {m['cohesion_pa'] / 1e3:.1f} ± {ci['cohesion_pa'] / 1e3:.1f} "
            f"| {e['phi_peak_deg']:+.1f} | {e['cohesion_pa'] / 1e3:+.1f}{pct} "
            f"| {'yes' if ok['phi_peak_deg'] else 'no'} / {'yes' if ok['cohesion_pa'] else 'no'} "
            f"| {r['cpu_time_s']:.0f} |")
    if not result["seeds_changed"]:
        lines += ["", ("Paired errors (the same samples): per seed, measured − the table's "
                       "value of that seed interpolated at the chosen parameters; mean ± 95 % "
                       "half-width over the seeds."), "",
                  ("| target φ*_P (°) | target c (kN/m) | φ*_P error per seed (°) | φ*_P paired "
                   "error (°) | c error per seed (kN/m) | c paired error (kN/m) |"),
                  "| --- | --- | --- | --- | --- | --- |"]
        for r in result["targets"]:
            if "paired" not in r:
                continue
            t, a, b = r["target"], r["paired"]["phi_peak_deg"], r["paired"]["cohesion_pa"]
            lines.append(
                f"| {t['phi_peak_deg']:g} | {t['cohesion_pa'] / 1e3:g} "
                f"| {', '.join(f'{v:+.1f}' for v in a['error_per_seed'])} "
                f"| {a['mean']:+.1f} ± {a['ci95']:.1f} "
                f"| {', '.join(f'{v / 1e3:+.1f}' for v in b['error_per_seed'])} "
                f"| {b['mean'] / 1e3:+.1f} ± {b['ci95'] / 1e3:.1f} |")
    s = result["summary"]
    lines += ["", (f"{s['n_within_both']} of {s['n_done']} targets within both budgets; "
                   f"|error φ*_P| ≤ {s['max_abs_error_phi_deg']:.1f}°, |error c| ≤ "
                   f"{s['max_abs_error_c_pa'] / 1e3:.1f} kN/m. CPU: "
                   f"{s['cpu_time_s']:.0f} s for the series, failed ones included "
                   f"({s['cpu_per_series_done_s']:.0f} s a series on average over the targets "
                   f"that finished), {result['sample_cpu_time_s']:.0f} s for the samples.")]
    return "\n".join(lines) + "\n"


def summarise(result: dict) -> dict:
    done = [r for r in result["targets"] if "failed" not in r]
    n_series = sum(len(result["protocol"]["seeds"]) for _ in result["targets"])
    cpu = sum(r["cpu_time_s"] for r in result["targets"])
    return {"n_targets": len(result["targets"]), "n_done": len(done),
            "n_within_both": sum(r["within_budget"]["phi_peak_deg"]
                                 and r["within_budget"]["cohesion_pa"] for r in done),
            "n_within_phi": sum(r["within_budget"]["phi_peak_deg"] for r in done),
            "n_within_c": sum(r["within_budget"]["cohesion_pa"] for r in done),
            "max_abs_error_phi_deg": max((abs(r["error"]["phi_peak_deg"]) for r in done),
                                         default=math.nan),
            "max_abs_error_c_pa": max((abs(r["error"]["cohesion_pa"]) for r in done),
                                      default=math.nan),
            "cpu_time_s": cpu, "cpu_per_series_s": cpu / n_series if n_series else math.nan,
            "cpu_per_series_done_s": (sum(r["cpu_time_s"] for r in done)
                                      / (len(done) * len(result["protocol"]["seeds"]))
                                      if done else math.nan)}


def main(argv=None) -> int:
    from slidesim.calibration import DEFAULT_TABLE, load_table
    from slidesim.calibration import _sample as cached_sample
    from slidesim.calibration_table import _model

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    parser.add_argument("--targets", default=DEFAULT_TARGETS,
                        help="PHI_DEG:C_PA,... (default: %(default)s)")
    parser.add_argument("--seeds", default=None,
                        help="replace the table's seeds (e.g. 4,5,6); the output says so")
    parser.add_argument("--retry-failed", action="store_true",
                        help="rerun the targets stored as failed")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="writes OUT.json and OUT.md (default: %(default)s)")
    args = parser.parse_args(argv)

    table = load_table(args.table)
    rows = _model(table, ["phi_peak_deg", "cohesion_pa"]).rows
    protocol, pressures = table_protocol(table, rows)
    seeds_changed = args.seeds is not None
    if seeds_changed:
        protocol["seeds"] = [int(s) for s in args.seeds.split(",")]
    targets = parse_targets(args.targets)
    out_json, out_md = args.out.with_suffix(".json"), args.out.with_suffix(".md")
    try:
        table_path = str(args.table.resolve().relative_to(ROOT))
    except ValueError:
        table_path = str(args.table)
    result = {"description": "calibration round trip: target → calibrate → biaxial series at "
                             "the table's protocol → φ*_P, c (benchmarks/calibration_round_trip.py)",
              "command": "python benchmarks/calibration_round_trip.py "
                         + " ".join(argv if argv is not None else sys.argv[1:]),
              "table": table_path, "n_table_points": len(rows), "protocol": protocol,
              "pressures_pa": pressures, "seeds_changed": seeds_changed,
              "commit": git_commit(), "python": platform.python_version(),
              "machine": platform.machine(), "targets": []}
    if out_json.exists():  # resume: keep the finished targets of the same protocol
        old = json.loads(out_json.read_text())
        if old.get("protocol") == protocol and old.get("pressures_pa") == pressures \
                and old.get("table") == table_path:
            result["targets"] = [r for r in old["targets"]
                                 if not (args.retry_failed and "failed" in r)]
            result["sample_cpu_time_s"] = old.get("sample_cpu_time_s", 0.0)
    done = {(r["target"]["phi_peak_deg"], r["target"]["cohesion_pa"]) for r in result["targets"]}

    cpu0 = time.process_time()
    for seed in protocol["seeds"]:  # the samples, once (cached as a sweep worker caches them)
        cached_sample(protocol["n_disks"], seed, protocol["aspect"], protocol["d_min_m"],
                      protocol["d_max_m"])
    result["sample_cpu_time_s"] = time.process_time() - cpu0
    print(f"protocol {protocol}, pressures {pressures}; samples {result['sample_cpu_time_s']:.0f}"
          " s CPU", flush=True)
    for phi, c in targets:
        if (phi, c) in done:
            print(f"target {phi:g}°, {c / 1e3:g} kN/m: already in {out_json}", flush=True)
            continue
        r = round_trip(table, phi, c, protocol, pressures)
        result["targets"].append(r)
        result["summary"] = summarise(result)
        write_json(out_json, result)
        p = r["parameters"]
        what = (r["failed"] if "failed" in r else
                f"φ*_P = {r['measured']['phi_peak_deg']:.2f} ± {r['ci95']['phi_peak_deg']:.2f}°, "
                f"c = {r['measured']['cohesion_pa'] / 1e3:.1f} ± "
                f"{r['ci95']['cohesion_pa'] / 1e3:.1f} kN/m")
        print(f"target {phi:g}°, {c / 1e3:g} kN/m → μ_s = {p['mu_s']:.3f}, μ_r = {p['mu_r']:.3f},"
              f" σ_a = {p['sigma_a_pa'] / 1e3:.1f} kN/m → {what}; {r['cpu_time_s']:.0f} s CPU",
              flush=True)
    order = {t: k for k, t in enumerate(targets)}
    result["targets"].sort(key=lambda r: order.get(
        (r["target"]["phi_peak_deg"], r["target"]["cohesion_pa"]), len(order)))
    for r in result["targets"]:  # the budget and the paired errors, from the stored values
        if "failed" in r:
            continue
        c = r["target"]["cohesion_pa"]
        tol_c = cohesion_budget(c)
        r["budget"]["cohesion_pa"] = tol_c
        r["within_budget"]["cohesion_pa"] = abs(r["error"]["cohesion_pa"]) <= tol_c
        if not seeds_changed:
            r["paired"] = paired_errors(table, rows, r)
    result["summary"] = summarise(result)
    write_json(out_json, result)
    out_md.write_text(markdown(result))
    print(markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
