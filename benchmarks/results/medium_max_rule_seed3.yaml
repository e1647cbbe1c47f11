# Jiufengershan slide, medium variant: quick.yaml with d 2-6 m (about 6 150 disks), between the
# quick (d 4-9 m) and the thesis-size full.yaml (d 1-4 m, which does not stand at these
# strengths). A second resolution of the same model. See README.md in this folder.
description: >-
  Medium Jiufengershan: same section and strengths as quick.yaml, d 2-6 m (about 6 150 disks),
  water table rising from 0 to 40 m.

section:
  file: ../../cases/jiufengershan/section.geojson

materials:
  # Table 5.1 contact parameters; d 2-6 m.
  L1: &layer
    density_kg_m3: 2600
    grains: {d_min_m: 2.0, d_max_m: 6.0, law: uniform_volume}
    mu_s: 0.3
    mu_r: 0.1
    sigma_a_n_m: 1.0e5
    bond: {delta_cre: 0.02, eps_n: 0.02, eps_t: 0.02}
  L2: *layer
  L3: *layer
  L4: *layer
  L5: *layer

interactions: []

lines:
  SR:
    mu_s: 0.3001
    mu_r: 0.1
    sigma_a_n_m: 1.0e5
    residual: {mu_s: 0.3001, sigma_a_n_m: 0.0}
    slip_weakening: {mu_0: 0.3001, mu_c: 0.0, d_c_m: 5.0}
  BF:
    mu_s: 0.7002
    mu_r: 0.1
    sigma_a_n_m: 1.0e5
    residual: {mu_s: 0.5008, sigma_a_n_m: 0.0}
  SS:
    mu_s: 0.1998
    mu_r: 0.1
    sigma_a_n_m: 0.0
  HS:
    mu_s: 0.0

triggers:
  water_table:
    rise_rate_m_s: 0.5         # quasi-static: <= sqrt(g <d>)/10 = 0.76 m/s for <d> = 5.8 m
    final_height_m: 40.0
    d_c_m: 5.0

solver:
  dt_s: 2.8e-3
  theta: 0.5
  convergence: max_velocity_change
  tolerance: 1.0e-4
  relative_tolerance: 1.0e-2

run:
  preparation:
    deposition: {seed: 3}
    # method creep: the cemented slab creeps down SR onto BF (SR at its friction limit), then
    # BF's cohesion forms at rest. SR stays at its residual strength (16.7 deg, c = 0): the creep
    # sheared it by metres, far beyond a bond's eps_t l (docs/preparation.md)
    relaxation: {max_velocity_m_s: 0.02, kinetic_energy_ratio: 1.0e-4, max_time_s: 30.0,
                 method: creep, cement_lines_at_rest: [BF]}
  duration_s: 300.0            # upper bound; the table reaches 40 m at 80 s
  stop: {kinetic_energy_j: 1.0e4, max_velocity_m_s: 0.05}
  output_interval_s: 1.0
  seed: 3
