# Between the bundled table's nodes (docs/calibration.md, "Round trip"): is the response linear
# where the look-up interpolates it? Same protocol as calibration/sweep_small.yaml, the column
# membrane written out (the bundled table's rows predate protocol.membrane and used it):
#   slidesim sweep calibration/sweep_midpoints.yaml --out calibration/results/midpoints.json --scheduler synchronous
# (0.3, 0.1, 0) is a node of the bundled table: it must give the same values.
mu_s: [0.3, 0.4]
mu_r: [0.05, 0.1]
sigma_a_pa: [0.0]
pressures_pa: [1.0e+5, 2.0e+5, 4.0e+5, 8.0e+5, 1.6e+6]
protocol:
  n_disks: 400
  seeds: [1, 2, 3]
  d_min_m: 1.0
  d_max_m: 4.0
  aspect: 2.0
  dt_s: 5.0e-3
  tolerance: 1.0e-3
  max_sweeps: 200
  strain_max: 0.10
  inertial_target: 4.0e-3
  membrane: column
