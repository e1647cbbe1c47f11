"""The tables of an ensemble: one row per member (``ensemble.csv``) and, per combination of
varied values, the mean, standard deviation, n and 95 % interval of the mean of each figure
(``ensemble_summary.csv`` / ``.json``).

The figures are the headline keys of each member's ``summary.json``
(:data:`slidesim.report.summary_keys.SUMMARY_KEYS`, docs/outputs.md). The interval of the mean of n
values x_i with mean x̄ and sample standard deviation s (ddof = 1) is

    x̄ ± t_{0.975, n−1} · s / √n        (Student's t, scipy.stats.t.ppf)

It needs n ≥ 2; with n = 1 the mean is the value and s and the interval are null. A figure a
member does not have (``critical_water_height_m`` of a slope that never failed) is left out of
its n. Members that failed, diverged or have not run yet are in ``ensemble.csv`` with their
status but not in the statistics.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

FIGURES: tuple[tuple[str, str], ...] = (
    ("critical_water_height_m", "m"),
    ("critical_time_s", "s"),
    ("max_velocity_mps", "m/s"),
    ("max_mean_velocity_mps", "m/s"),
    ("runout_front_m", "m"),
    ("runout_com_m", "m"),
    ("max_overlap_m", "m"),
    ("final_water_level_m", "m"),
    ("sim_time_s", "s"),
    ("n_steps", "1"),
    ("nonconverged_steps", "1"),
    ("mean_sweeps", "1"),
    ("n_disks", "1"),
    ("wall_time_s", "s"),
    ("wall_time_preparation_s", "s"),
)
"""The summary.json figures of the tables: (key, unit)."""

CONFIDENCE = 0.95
PENDING, FAILED = "pending", "failed"
STATS = ("n", "mean", "std", "ci95_low", "ci95_high", "ci95_half_width")


def mean_interval(values: list[float], confidence: float = CONFIDENCE) -> dict[str, Any]:
    """n, mean, sample standard deviation and the Student-t interval of the mean."""
    from scipy.stats import t

    n = len(values)
    out: dict[str, Any] = dict.fromkeys(STATS)
    out["n"] = n
    if n == 0:
        return out
    mean = math.fsum(values) / n
    out["mean"] = mean
    if n < 2:
        return out
    std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1))
    half = float(t.ppf(0.5 + confidence / 2, n - 1)) * std / math.sqrt(n)
    out.update(std=std, ci95_low=mean - half, ci95_high=mean + half, ci95_half_width=half)
    return out


def _usable(row: dict) -> bool:
    status = row["status"]
    return status not in (PENDING, FAILED) and not status.startswith("diverged")


def member_row(member, summary: dict | None, error: str | None) -> dict[str, Any]:
    """One row of ``ensemble.csv``: member, varied values, seeds, status, error, figures."""
    status = summary.get("status", FAILED) if summary else (FAILED if error else PENDING)
    row: dict[str, Any] = {"member": member.id, "combination": member.combination,
                           **member.values, "seed": member.seed,
                           "deposition_seed": member.deposition_seed, "status": status,
                           "error": error or (summary or {}).get("error")}
    for key, _ in FIGURES:
        value = (summary or {}).get(key)
        row[key] = value if isinstance(value, (int, float)) and not isinstance(value, bool) \
            else None
    return row


def combinations(rows: list[dict], keys: list[str]) -> list[dict[str, Any]]:
    """Per combination of varied values: the members, how many are usable, failed and
    pending, and :func:`mean_interval` of every figure over the usable members."""
    out = []
    for ci in sorted({r["combination"] for r in rows}):
        group = [r for r in rows if r["combination"] == ci]
        usable = [r for r in group if _usable(r)]
        out.append({
            "combination": ci, "values": {k: group[0][k] for k in keys},
            "members": len(group), "finished": len(usable),
            "failed": sum(r["status"] == FAILED or r["status"].startswith("diverged")
                          for r in group),
            "pending": sum(r["status"] == PENDING for r in group),
            "figures": {key: {"unit": unit, **mean_interval(
                [float(r[key]) for r in usable if r[key] is not None])}
                for key, unit in FIGURES}})
    return out


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, (list, dict, bool)):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)
    return value


def _csv_text(header: list[str], rows: list[list[Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[_cell(v) for v in row] for row in rows])
    return buffer.getvalue()


def write_tables(out: Path, rows: list[dict], keys: list[str], spec: dict) -> list[dict]:
    """Write ``ensemble.csv``, ``ensemble_summary.csv`` and ``ensemble_summary.json``
    atomically into ``out``; returns the combinations (:func:`combinations`)."""
    from slidesim.io.atomic import write_text

    header = list(rows[0]) if rows else ["member"]
    write_text(out / "ensemble.csv", _csv_text(header, [list(r.values()) for r in rows]))
    combos = combinations(rows, keys)
    long_rows = [[c["combination"], *(c["values"][k] for k in keys), key, f["unit"],
                  *(f[s] for s in STATS)]
                 for c in combos for key, f in c["figures"].items()]
    write_text(out / "ensemble_summary.csv",
               _csv_text(["combination", *keys, "figure", "unit", *STATS], long_rows))
    doc = {"format": spec["format"] + "-summary", "version": spec["version"],
           "case": spec["case"], "vary": spec["vary"], "seeds": spec["seeds"],
           "confidence": CONFIDENCE,
           "interval": "mean ± t_{0.975, n-1} s / sqrt(n) (Student's t; s with ddof = 1)",
           "combinations": combos}
    write_text(out / "ensemble_summary.json", json.dumps(doc, indent=1, allow_nan=False))
    return combos


def _number(value: Any, spec: str = ".4g") -> str:
    return "—" if value is None else f"{value:{spec}}"


def summary_text(combos: list[dict]) -> str:
    """The summary as a readable table, one block per combination."""
    from slidesim.ensemble_spec import value_text

    lines = []
    for c in combos:
        values = ", ".join(f"{k} = {value_text(v)}" for k, v in c["values"].items())
        state = f"{c['finished']} of {c['members']} members finished"
        state += f", {c['failed']} failed" if c["failed"] else ""
        state += f", {c['pending']} pending" if c["pending"] else ""
        lines.append(f"combination {c['combination']}" + (f": {values}" if values else "")
                     + f" ({state})")
        lines.append(f"  {'figure':<26} {'unit':<4} {'n':>3} {'mean':>11} {'std':>10} "
                     f"{'95 % interval of the mean':>27}")
        for key, f in c["figures"].items():
            interval = ("—" if f["ci95_low"] is None else
                        f"[{_number(f['ci95_low'])}, {_number(f['ci95_high'])}]")
            lines.append(f"  {key:<26} {f['unit']:<4} {f['n']:>3} {_number(f['mean']):>11} "
                         f"{_number(f['std'], '.3g'):>10} {interval:>27}")
    return "\n".join(lines)
