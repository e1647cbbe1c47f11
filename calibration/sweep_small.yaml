# The bundled small calibration table (docs/calibration.md):
#   slidesim sweep calibration/sweep_small.yaml --out slidesim/data/calibration_table_small.json
# 3 × 2 × 2 = 12 points, one biaxial series of 5 pressures per seed, the reduced protocol of
# docs/labtests.md (400 disks, Δt = 5e-3 s at 1 MN/m, tolerance 1e-3, I = 4e-3, ε1 ≤ 0.10)
# with 3 seeds (errors: 95 % half-widths over the seeds).
mu_s: [0.1, 0.3, 0.5]
mu_r: [0.0, 0.1]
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
