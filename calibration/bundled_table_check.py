"""Does a point of the bundled table reproduce today, and if not, is the column membrane's
drop rule the cause? (docs/calibration.md, "The table node does not reproduce exactly").

    python calibration/bundled_table_check.py --mu-s 0.3 --mu-r 0.1 --sigma-a 0 --seed 2
    python calibration/bundled_table_check.py --mu-s 0.3 --mu-r 0.1 --sigma-a 0 --seed 2 --no-drop

Reruns one seed's series of a row of ``slidesim/data/calibration_table_small.json`` at the
row's protocol with the column membrane (the table's rows predate ``protocol.membrane``) and
prints, as JSON, the stored and the new φ*_P (°), c (N/m) and φ*_R (°), each test's peak
with today's search and over the whole curve (the rule that skips the curve's last half
window came after the table), and each test's steps with inactive membrane disks.
``--no-drop`` keeps every membrane disk active, i.e. the column as it was when the table was
made (before the rule that drops the force of a disk that has left the membrane).
About 20–35 s of CPU.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from slidesim.calibration import DEFAULT_TABLE, Protocol, _sample, load_table
from slidesim.labtests.biaxial import run_series, running_mean
from slidesim.labtests.membrane import MembranePressure
from slidesim.labtests.mohr_coulomb import fit_envelope


def _every_disk_active(x, r, idx, *rest):
    return np.ones(len(idx), bool)


def check(mu_s: float, mu_r: float, sigma_a: float, seed: int, no_drop: bool) -> dict:
    """The stored and the rerun values of one seed of a bundled-table row (module doc)."""
    row = next(r for r in load_table(DEFAULT_TABLE)["points"]
               if (r["mu_s"], r["mu_r"], r["sigma_a_pa"]) == (mu_s, mu_r, sigma_a))
    k = row["protocol"]["seeds"].index(seed)
    protocol = Protocol(**{**row["protocol"], "membrane": "column", "seeds": [seed]})
    original = MembranePressure._active
    if no_drop:
        MembranePressure._active = staticmethod(_every_disk_active)
    try:
        cpu = time.process_time()
        sample = _sample(protocol.n_disks, seed, protocol.aspect, protocol.d_min_m,
                         protocol.d_max_m)
        series = run_series(sample, row["pressures_pa"], mu_s, mu_r, sigma_a,
                            protocol.settings())
        cpu = time.process_time() - cpu
    finally:
        MembranePressure._active = original
    whole = [float(running_mean(t.q, protocol.settings().smooth_points).max()) + t.pressure
             for t in series.tests]
    whole_curve = fit_envelope(whole, [t.pressure for t in series.tests])
    stored = row["per_seed"]
    return {
        "point": [mu_s, mu_r, sigma_a], "seed": seed, "no_drop": no_drop, "cpu_s": cpu,
        "stored": {"phi_peak_deg": stored["phi_peak_deg"][k],
                   "cohesion_pa": stored["cohesion_pa"][k],
                   "phi_res_deg": stored["phi_res_deg"][k]},
        "now": {"phi_peak_deg": series.peak.phi_deg, "cohesion_pa": series.peak.cohesion,
                "phi_res_deg": series.residual.phi_deg},
        "now_peak_over_the_whole_curve": {"phi_peak_deg": whole_curve.phi_deg,
                                          "cohesion_pa": whole_curve.cohesion},
        "membrane_dropped_steps": [t.membrane_dropped_steps for t in series.tests],
        "n_steps": [t.n_steps for t in series.tests],
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mu-s", type=float, required=True)
    parser.add_argument("--mu-r", type=float, required=True)
    parser.add_argument("--sigma-a", type=float, required=True, help="N/m")
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--no-drop", action="store_true", help="keep every column-membrane "
                        "disk active (the column before the drop rule)")
    a = parser.parse_args(argv)
    print(json.dumps(check(a.mu_s, a.mu_r, a.sigma_a, a.seed, a.no_drop), indent=1))


if __name__ == "__main__":
    main()
