# Jiufengershan slide, quick variant: the same section and parameters as full.yaml with grains
# scaled up so the slab holds about 2 250 disks (<= 2 500). See README.md in this folder.
description: >-
  Quick Jiufengershan: same section and strengths as full.yaml, d 4-9 m (about 2 250 disks),
  water table rising from 0 to 40 m.

section:
  file: section.geojson

materials:
  # Table 5.1 contact parameters; d 4-9 m keeps the mean disk area of d 3-12 m (pi/4 d_min d_max
  # = 9 pi m2) while every disk fits in a 10 m layer: 75 656 m2 x 0.84 / 28.3 m2 = 2 248 disks.
  L1: &layer
    density_kg_m3: 2600
    grains: {d_min_m: 4.0, d_max_m: 9.0, law: uniform_volume}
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
  dt_s: 4.0e-3                 # criterion 0.05 sqrt(r_min/g) = 0.0226 s for r_min = 2 m
  theta: 0.5
  # the stopping rule is the default one (the largest velocity correction 1e-4 m/s, or 1e-2
  # of the fastest disk's speed, at most 1 000 sweeps): chosen by the speed-against-error
  # studies of docs/benchmarks.md, "Stopping rules on the reference case", and docs/engine.md,
  # "The largest correction, and a slab of 6 000 disks"; it replaced a hand-set floor of 80
  # sweeps a step

run:
  preparation:
    deposition: {seed: 1}
    # method creep: the cemented slab creeps down SR onto BF (SR at its friction limit), then
    # BF's cohesion forms at rest. SR stays at its residual strength (16.7 deg, c = 0): the creep
    # sheared it by metres, far beyond a bond's eps_t l (docs/preparation.md)
    relaxation: {max_velocity_m_s: 0.02, kinetic_energy_ratio: 1.0e-4, max_time_s: 30.0,
                 method: creep, cement_lines_at_rest: [BF]}
  duration_s: 300.0            # upper bound; the table reaches 40 m at 80 s
  stop: {kinetic_energy_j: 1.0e4, max_velocity_m_s: 0.05}
  output_interval_s: 1.0
  seed: 1
