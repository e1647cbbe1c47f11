# The calibration table at the certified protocol, part 2 of 2: where the structure of
# calibration/sweep_certified.yaml fails (docs/calibration.md, "A table at the certified
# protocol (in progress)"). Run after part 1, into the same table:
#   slidesim sweep calibration/sweep_certified_checks.yaml --out calibration/results/certified_table.json --workers 1
#
# The four corners of the plane's φ*_P range, μ_s {0.1, 0.5} × μ_r {0, 0.1} (≈ 15–44° in the
# 400-disk table), at the two ends of the adhesions the c range needs:
# - σ_a = 400 kN/m: c ≈ 500 kN/m at φ*_P ≈ 45° needs σ_a ≈ c / (β tan φ*_P) ≈ 400 kN/m
#   (p/σ_a = 0.25–4 at the protocol's pressures);
# - σ_a = 25 kN/m: c ≈ 10–30 kN/m; p/σ_a = 4–64, where the cemented peak may no longer be the
#   largest q before ε1 = 0.005 at the highest pressures (the peak-only protocol's own limit).
# Each is compared seed by seed (the same samples) with its σ_a = 100 kN/m node of the plane:
# the structure holds where φ*_P moves by less than 1° and c is within 10 % of
# β(μ_s, μ_r) σ_a tan φ*_P, and every test's peak lies before the end of its curve.
# 8 points, 32 series.
mu_s: [0.1, 0.5]
mu_r: [0.0, 0.1]
sigma_a_pa: [2.5e+4, 4.0e+5]
protocol:
  name: peak
  seeds: [1, 2, 3, 4]
