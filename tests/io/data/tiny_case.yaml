# A tiny case for the runner's end-to-end test: one layer of about 30 disks on a 15 deg floor
# SR held by a toe BF, a water table rising parallel to SR. Runs in seconds.
description: tiny runner test case
section:
  domains:
    - name: L1
      material: rock
      polygon: [[0, 4.02], [15, 0], [15, 3], [0, 7.02]]
  lines:
    - {name: SR, role: rupture_surface, points: [[0, 4.02], [15, 0]]}
    - {name: BF, role: buttress, points: [[15, 0], [15, 4]]}
    - {name: HS, role: wall, points: [[0, 8], [0, 4.02]]}
materials:
  rock:
    grains: {d_min_m: 0.9, d_max_m: 1.3}
    mu_s: 0.5
    mu_r: 0.1
    sigma_a_n_m: 0.0
lines:
  SR: {mu_s: 0.4, mu_r: 0.1, slip_weakening: {mu_c: 0.1, d_c_m: 0.5}}
  BF: {mu_s: 0.4}
triggers:
  water_table: {rise_rate_m_s: 4.0, final_height_m: 2.0, d_c_m: 1.0}
solver: {dt_s: 5.0e-3, convergence: mean_impulse_change, tolerance: 1.0e-3, max_sweeps: 100}
run:
  preparation:
    deposition: {seed: 2}
    relaxation: {max_velocity_m_s: 0.05, kinetic_energy_ratio: 1.0e-3, max_time_s: 2.0}
  duration_s: 0.6
  stop: {kinetic_energy_j: 1.0, max_velocity_m_s: 1.0e-3}
  output_interval_s: 0.1
  seed: 2
