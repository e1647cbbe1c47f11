"""The progress of a calibration table as Markdown: every finished series, then every point.

    python calibration/table_progress.py calibration/results/certified_table.json

Series: (μ_s, μ_r, σ_a), seed, φ*_P, c, A* = c / tan φ*_P, β = A*/σ_a, the latest peak of
its tests (ε_q: a cemented peak lies near 0.001; one near the end of a test stopped at
ε1 = 0.005 means the largest q had not passed, the peak-only protocol's limit), the
non-converged steps and the CPU time. Points: the mean over their seeds with the stored 95 %
half-widths (Student's t over the seeds). Totals: series, points, CPU seconds.
"""

from __future__ import annotations

import argparse
import math

from slidesim.calibration import load_table


def _series_rows(table: dict) -> list[str]:
    out = ["| μ_s | μ_r | σ_a (kN/m) | seed | φ*_P (°) | c (kN/m) | A* (kN/m) | β = A*/σ_a "
           "| latest peak ε_q | non-converged steps | CPU s |", "|" + " --- |" * 11]
    for e in sorted(table.get("series", []), key=lambda e: (e["sigma_a_pa"], e["mu_r"],
                                                            e["mu_s"], e["seed"])):
        s = e["summary"]
        adhesion = s["adhesion_pa"]
        beta = adhesion / e["sigma_a_pa"] if e["sigma_a_pa"] > 0 else math.nan
        latest = max(t["eps_q_peak"] for t in s["tests"])
        out.append(f"| {e['mu_s']:g} | {e['mu_r']:g} | {e['sigma_a_pa'] / 1e3:g} | {e['seed']} "
                   f"| {s['phi_peak_deg']:.2f} | {s['cohesion_peak_pa'] / 1e3:.1f} "
                   f"| {adhesion / 1e3:.1f} | {beta:.2f} | {latest:.4f} "
                   f"| {s['nonconverged_steps']} | {e['cpu_time_s']:.0f} |")
    return out


def _point_rows(table: dict) -> list[str]:
    out = ["| μ_s | μ_r | σ_a (kN/m) | protocol | seeds | φ*_P (°) | c (kN/m) | A* (kN/m) "
           "| CPU s |", "|" + " --- |" * 9]
    for r in sorted(table["points"], key=lambda r: (r["sigma_a_pa"], r["mu_r"], r["mu_s"])):
        head = (f"| {r['mu_s']:g} | {r['mu_r']:g} | {r['sigma_a_pa'] / 1e3:g} "
                f"| {r.get('protocol_name') or '—'} | {r['protocol']['seeds']} ")
        if "failed" in r:
            out.append(head + f"| failed: {r['failed']} | | | |")
            continue
        err = r["errors"]
        out.append(head + f"| {r['phi_peak_deg']:.2f} ± {err['phi_peak_deg']:.2f} "
                   f"| {r['cohesion_pa'] / 1e3:.1f} ± {err['cohesion_pa'] / 1e3:.1f} "
                   f"| {r['adhesion_pa'] / 1e3:.1f} | {r.get('cpu_time_s', math.nan):.0f} |")
    return out


def report(table: dict) -> str:
    """The Markdown report of a table (:func:`slidesim.calibration.load_table`)."""
    series = table.get("series", [])
    cpu = sum(e["cpu_time_s"] for e in series)
    lines = [f"{len(series)} series, {len(table['points'])} points; {cpu:.0f} s of CPU in the "
             f"series" + (f" ({cpu / len(series):.0f} s a series)" if series else ""), ""]
    lines += _series_rows(table) + [""] + _point_rows(table)
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", help="calibration table file (JSON)")
    print(report(load_table(parser.parse_args(argv).table)))


if __name__ == "__main__":
    main()
