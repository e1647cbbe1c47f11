# Jiufengershan slide, thesis-size model (full.yaml) with its layers cemented to each other:
# sigma_a = 100 kN/m between layers too (thesis 5.3.2 has 0), and SR at its residual strength after
# the creep (as quick.yaml). A test of why full.yaml's d 1-4 m slab finds no equilibrium on SR.
# Measured (docs/preparation.md, "Status of the full case"): it does not stand either (the slab
# rests only at mu_SR = 0.354), so the layer interfaces are not the reason.
description: >-
  Jiufengershan (Chi-Chi 1999) bedding-parallel slab, 5 layers x 10 m on a 21 deg rupture
  surface, water table rising from 0 to 40 m; thesis chapter 5 parameters (tables 5.1, 5.2).

section:
  file: section.geojson        # layers L1 (on SR) .. L5 (top); lines SR, BF, SS, HS

materials:
  # Table 5.1: mu_s 0.3, mu_r 0.1, sigma_a 100 kN/m (peak: phi*_P 38.5 deg, c_P 88 kN/m).
  L1: &layer
    density_kg_m3: 2600
    grains: {d_min_m: 1.0, d_max_m: 4.0, law: uniform_volume}
    mu_s: 0.3
    mu_r: 0.1
    sigma_a_n_m: 1.0e5
    bond: {delta_cre: 0.02, eps_n: 0.02, eps_t: 0.02}
  L2: *layer
  L3: *layer
  L4: *layer
  L5: *layer

# Between different layers mu_s and mu_r stay; sigma_a as within a layer (the thesis has 0).
interactions:
  - {between: [L1, L2], sigma_a_n_m: 1.0e5}
  - {between: [L1, L3], sigma_a_n_m: 1.0e5}
  - {between: [L1, L4], sigma_a_n_m: 1.0e5}
  - {between: [L1, L5], sigma_a_n_m: 1.0e5}
  - {between: [L2, L3], sigma_a_n_m: 1.0e5}
  - {between: [L2, L4], sigma_a_n_m: 1.0e5}
  - {between: [L2, L5], sigma_a_n_m: 1.0e5}
  - {between: [L3, L4], sigma_a_n_m: 1.0e5}
  - {between: [L3, L5], sigma_a_n_m: 1.0e5}
  - {between: [L4, L5], sigma_a_n_m: 1.0e5}

lines:
  # Table 5.2 through (5.1)-(5.4): mu_s = tan(phi*), sigma_a = A* = c / tan(phi*).
  SR:                          # peak 16.7 deg / 30 kPa; residual 16.7 deg / 0; weakened 0 deg
    mu_s: 0.3001               # tan 16.7 deg
    mu_r: 0.1
    sigma_a_n_m: 1.0e5         # 30 kPa / tan 16.7 deg
    residual: {mu_s: 0.3001, sigma_a_n_m: 0.0}
    slip_weakening: {mu_0: 0.3001, mu_c: 0.0, d_c_m: 5.0}
  BF:                          # peak 35 deg / 70 kPa; residual 26.6 deg / 0
    mu_s: 0.7002               # tan 35 deg
    mu_r: 0.1
    sigma_a_n_m: 1.0e5         # 70 kPa / tan 35 deg
    residual: {mu_s: 0.5008, sigma_a_n_m: 0.0}   # tan 26.6 deg
  SS:                          # residual = weakened 11.3 deg / 0
    mu_s: 0.1998               # tan 11.3 deg
    mu_r: 0.1
    sigma_a_n_m: 0.0
  HS:                          # head scarp: a frictionless container wall
    mu_s: 0.0

triggers:
  water_table:                 # parallel to the bedding (SR): F_p = V gamma_w cos(theta)
    rise_rate_m_s: 0.4         # quasi-static: <= sqrt(g <d>)/10 = 0.43 m/s for <d> = 1.85 m
    final_height_m: 40.0       # thesis: failure at about 22.5 m
    d_c_m: 5.0
    gamma_w_n_m3: 9810

solver:
  dt_s: 2.0e-3                 # criterion 0.05 sqrt(r_min/g) = 0.0113 s for r_min = 0.5 m; the
                               # same fraction (0.18) of it as quick.yaml's 4e-3 s
  theta: 0.5
  tolerance: 1.0e-3
  max_sweeps: 200
  convergence: mean_impulse_change

run:
  preparation:
    deposition: {seed: 1}
    # method creep: the cemented slab creeps onto BF (SR at its friction limit), then SR's and
    # BF's cohesion form at rest (docs/preparation.md; measured on quick.yaml)
    # allow_unrelaxed: this slab does not come to rest (measured: it fails during the 60 s
    # equilibrate stage, docs/preparation.md "Status of the full case"); that is the finding
    # this case exists to show, so `run` goes on from it (status *_unrelaxed) instead of exit 3
    relaxation: {max_velocity_m_s: 0.01, kinetic_energy_ratio: 1.0e-4, max_time_s: 60.0,
                 method: creep, cement_lines_at_rest: [BF], allow_unrelaxed: true}
  duration_s: 300.0            # upper bound; the table reaches 40 m at 100 s
  stop: {kinetic_energy_j: 1.0e4, max_velocity_m_s: 0.05}
  output_interval_s: 1.0
  seed: 1
