"""The column-collapse benchmark scene, at a tiny size."""

import numpy as np

from slidesim import bench_column


def test_a_released_column_spreads_and_the_run_reports_its_figures():
    state = bench_column.settled_column(120, aspect=2.0, settle_s=0.3)
    x, r, width = state
    # settled behind the gate: within 1 % of the smallest diameter of the walls
    tol = 0.01 * 2 * bench_column.R_MIN
    assert np.all(x[:, 0] - r >= -tol) and np.all(x[:, 0] + r <= width + tol)
    res = bench_column.collapse(state, "coloured_gauss_seidel", tolerance=1e-2, duration=1.0,
                                aspect=2.0)
    assert res.simulated_s >= 1.0 - 1e-9 and res.n_disks == 120
    assert len(res.front_m) == 1  # only t = 1 s lies within the run
    # released, the column flows past its gate: the front moves by at least a grain
    assert res.front_m[0] > res.front_initial_m + 2 * bench_column.R_MIN
    assert res.cpu_per_simulated_s > 0 and res.sweeps_per_step >= 1
    assert 0 <= res.max_overlap_rel < 0.05
