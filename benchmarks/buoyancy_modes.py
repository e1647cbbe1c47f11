"""Buoyancy by centre or by submerged area on a run's prepared slab (docs/jiufengershan.md).

For a run's result file (its relaxed positions, ``disks/reference_position``) and its case,
prints the solid area carrying pore pressure as the table rises, in both modes
(``triggers.water_table.buoyancy``): centre, π r² of the disks whose centre is below the table;
area, the part of each disk below it. It is a property of the packing only (no simulation):
how far the two loadings differ at each height. With ensemble folders (``slidesim ensemble``
with ``--vary triggers.water_table.buoyancy=...``) it also collects their members' figures.

    python benchmarks/buoyancy_modes.py cases/jiufengershan/quick.yaml RUN/result.h5 \
        --ensemble ENS_CENTRE --ensemble ENS_AREA --json OUT.json
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import h5py
import numpy as np

from slidesim.case import load_case
from slidesim.loads.water_table import WaterTable, submerged_area

HEIGHTS = (5.0, 10.0, 15.0, 20.0, 22.0, 23.0, 23.3, 25.0, 30.0)
MEMBER_KEYS = ("critical_water_height_m", "max_velocity_mps", "max_mean_velocity_mps",
               "runout_front_m", "runout_com_m", "n_steps", "nonconverged_steps", "mean_sweeps",
               "n_disks", "wall_time_s", "wall_time_preparation_s")


def wetted_area(case_path: str, result: str, h_max: float = 30.0, dh: float = 0.01) -> dict:
    """Solid area (m², per metre of slice) carrying pressure at each height, by mode."""
    loaded = load_case(case_path)
    geometry = WaterTable.from_case(loaded.case, loaded.section).geometry
    with h5py.File(result, "r") as f:
        r = f["disks/radius"][:]
        x = f["disks/reference_position"][:]
    heights = np.arange(0.0, h_max + dh / 2, dh)
    centre, area = np.empty_like(heights), np.empty_like(heights)
    for k, h in enumerate(heights):
        d = geometry.depth(x, h)
        centre[k] = np.pi * (r[d > 0] ** 2).sum()
        area[k] = submerged_area(d, r).sum()
    diff = area - centre
    rise = heights >= 5.0
    rows = [{"h_m": h, "centre_m2": float(np.interp(h, heights, centre)),
             "area_m2": float(np.interp(h, heights, area))} for h in HEIGHTS if h <= h_max]
    return {"rows": rows,
            "area_minus_centre_m2": {"max_abs": float(np.abs(diff).max()),
                                     "rms_above_5m": float(np.sqrt(np.mean(diff[rise] ** 2))),
                                     "mean_above_5m": float(diff[rise].mean())},
            "wetted_area_per_metre_m2": float(np.polyfit(heights[rise], area[rise], 1)[0]),
            "largest_disk_m2": float(np.pi * r.max() ** 2)}


def ensemble_members(folder: str) -> list[dict]:
    """One dict per member of an ensemble folder: its varied values, seed and figures."""
    out = []
    with open(Path(folder) / "ensemble.csv", newline="") as f:
        for row in csv.DictReader(f):
            summary = json.loads((Path(folder) / "members" / row["member"] /
                                  "summary.json").read_text())
            static = summary.get("static_phase") or {}
            out.append({"member": row["member"], "seed": int(row["seed"]),
                        "buoyancy": row.get("triggers.water_table.buoyancy"),
                        "status": summary["status"],
                        **{k: summary.get(k) for k in MEMBER_KEYS},
                        "static_ratio_5_10": static.get("ratio_dT_over_mu_dN"),
                        "static_ratio_5_11": static.get("ratio_dBF_over_minus_dT")})
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("result", help="a run's result.h5 (its relaxed positions)")
    ap.add_argument("--ensemble", action="append", default=[], help="an ensemble folder")
    ap.add_argument("--json", help="write everything to this file")
    args = ap.parse_args(argv)
    out = {"wetted_area": wetted_area(args.case, args.result),
           "members": [m for e in args.ensemble for m in ensemble_members(e)]}
    w = out["wetted_area"]
    print(f"{'h (m)':>6} {'centre (m²)':>12} {'area (m²)':>12} {'area − centre':>14}")
    for row in w["rows"]:
        print(f"{row['h_m']:6.1f} {row['centre_m2']:12.0f} {row['area_m2']:12.0f} "
              f"{row['area_m2'] - row['centre_m2']:14.0f}")
    print("area − centre above 5 m:", {k: round(v, 1) for k, v in
                                       w["area_minus_centre_m2"].items()},
          f"(wetted area grows by {w['wetted_area_per_metre_m2']:.0f} m² per metre of table)")
    for m in out["members"]:
        print(f"{m['buoyancy']:>7} seed {m['seed']}: h_c {m['critical_water_height_m']}, "
              f"static {m['static_ratio_5_10']}, {m['static_ratio_5_11']}, "
              f"sweeps/step {m['mean_sweeps']:.1f}, steps {m['n_steps']}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
