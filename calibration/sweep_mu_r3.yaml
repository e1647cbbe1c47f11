# The bundled table's grid with a node at μ_r = 0.05 (docs/calibration.md, "Round trip": φ*_P is
# concave in μ_r, and the look-up's linear interpolation between μ_r = 0 and 0.1 reads it 2–3° low):
#   slidesim sweep calibration/sweep_mu_r3.yaml --out calibration/results/table_mu_r3.json --scheduler synchronous
# The protocol of calibration/sweep_small.yaml with the column membrane written out (the bundled
# table's rows predate protocol.membrane and used it). μ_s = 0.1 is left out: with today's engine
# its series diverge again after the Δt/2 retry at this membrane (the first run of this spec with
# mu_s: [0.1, 0.3, 0.5] stored (0.1, 0, 0) and (0.1, 0.05, 0) as failed, kept in the table file).
# 2 × 3 × 2 = 12 points.
mu_s: [0.3, 0.5]
mu_r: [0.0, 0.05, 0.1]
sigma_a_pa: [0.0, 1.0e+5]
# p/σ_a = 1–16 at σ_a = 100 kN/m: the pressures that resolve c (docs/labtests.md, LOW_P)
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
