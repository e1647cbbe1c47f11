"""The bundled calibration table as a figure, for docs/calibration.md.

``python docs/gen_calibration_figure.py [--table PATH] [--out PNG]`` draws φ*_P and c of every
table point against μ_s (one curve per μ_r and σ_a) and against σ_a (one curve per μ_r and μ_s),
with the 95 % half-widths stored in the table (``errors``; over the seeds for the bundled table)
as error bars. Default: the table installed with the package into
docs/figures/calibration/table_small.png. Reads the table only; no simulation.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "figures" / "calibration" / "table_small.png"


def rows_of(table: dict) -> list[dict]:
    """The successful rows of the table's main protocol (the one the look-up uses)."""
    from slidesim.calibration_table import _model

    return _model(table, ["phi_peak_deg", "cohesion_pa"]).rows


def draw(table: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = rows_of(table)
    mu_s = sorted({r["mu_s"] for r in rows})
    mu_r = sorted({r["mu_r"] for r in rows})
    sigma_a = sorted({r["sigma_a_pa"] for r in rows})
    at = {(r["mu_s"], r["mu_r"], r["sigma_a_pa"]): r for r in rows}
    quantities = (("phi_peak_deg", "φ*_P (°)", 1.0), ("cohesion_pa", "c (kN/m)", 1e3))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^v<>"

    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for col, (q, label, scale) in enumerate(quantities):
        ax = axes[0, col]  # against μ_s: one curve per (μ_r, σ_a)
        k = 0
        for i, b in enumerate(mu_r):
            for j, s in enumerate(sigma_a):
                pts = [at[(a, b, s)] for a in mu_s]
                ax.errorbar([a + 0.004 * (k - 1.5) for a in mu_s],
                            [p[q] / scale for p in pts],
                            yerr=[p["errors"][q] / scale for p in pts],
                            color=colours[i], marker=markers[j], capsize=3,
                            ls="-" if j == 0 else "--",
                            label=f"μ_r = {b:g}, σ_a = {s / 1e3:g} kN/m")
                k += 1
        ax.set(xlabel="μ_s", ylabel=label, title=f"{label.split(' ')[0]} against μ_s")
        ax.legend(fontsize=8)
        ax = axes[1, col]  # against σ_a: one curve per (μ_r, μ_s)
        k = 0
        for i, b in enumerate(mu_r):
            for j, a in enumerate(mu_s):
                pts = [at[(a, b, s)] for s in sigma_a]
                ax.errorbar([s / 1e3 + 1.2 * (k - 2.5) for s in sigma_a],
                            [p[q] / scale for p in pts],
                            yerr=[p["errors"][q] / scale for p in pts],
                            color=colours[i], marker=markers[j], capsize=3,
                            ls="-" if i == 0 else "--",
                            label=f"μ_r = {b:g}, μ_s = {a:g}")
                k += 1
        ax.set(xlabel="σ_a (kN/m)", ylabel=label, title=f"{label.split(' ')[0]} against σ_a")
        ax.legend(fontsize=8, ncol=2)
    for ax in axes[:, 1]:
        ax.axhline(0.0, color="0.6", lw=0.8)
    proto = rows[0]["protocol"]
    fig.suptitle(f"calibration table: {len(rows)} points, {proto['n_disks']} disks, seeds "
                 f"{proto['seeds']}, tolerance {proto['tolerance']:g}; bars: stored 95 % "
                 "half-widths (markers offset sideways for legibility)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    from slidesim.calibration_table import DEFAULT_TABLE, load_table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    print(draw(load_table(args.table), args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
