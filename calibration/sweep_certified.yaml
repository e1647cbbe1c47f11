# The calibration table at the certified protocol (docs/calibration.md, "A table at the
# certified protocol (in progress)"), part 1 of 2: the φ* plane.
#   slidesim sweep calibration/sweep_certified.yaml --out calibration/results/certified_table.json --workers 1
# Resumable: every finished series is kept in the table, a rerun computes only what is missing.
#
# The thesis' structure keeps the table small: φ*_P is set by μ_s and μ_r alone, and
# A* = c / tan φ*_P ≈ β σ_a (eq. 3.15; β = 1.24 ± 0.04 at this protocol, measured at μ_s 0.3,
# μ_r 0.1, σ_a 50–200 kN/m). So the (μ_s, μ_r) plane is measured at one adhesion,
# σ_a = 100 kN/m (where the protocol was certified), and σ_a enters through β:
# c = β(μ_s, μ_r) σ_a tan φ*_P. calibration/sweep_certified_checks.yaml measures where that
# structure fails.
#
# φ*_P ≈ 15–45°: μ_s 0.1–0.5 spans it at μ_r = 0–0.1 in the 400-disk table (15–44°); three
# μ_s nodes because φ*_P is concave in μ_s (21, 36, 43° at μ_r 0.1), and μ_r nodes 0.05 apart
# because it is concave in μ_r too (a 0.1 spacing read it 2–3° low, docs/calibration.md,
# "Round trip"); μ_r = 0.15 (last) in case 0.1 stops short of 45° at n = 1600.
# 4 seeds a point: one series scatters by 4.5 % on c and 0.49° on φ*_P, so the mean of 4 is
# within 10 % at 95 % (docs/labtests.md, "The cemented peak alone"). 12 points, 48 series.
mu_s: [0.1, 0.3, 0.5]
mu_r: [0.0, 0.05, 0.1, 0.15]
sigma_a_pa: [1.0e+5]
# pressures: the protocol's, 0.1–1.6 MN/m
protocol:
  name: peak
  seeds: [1, 2, 3, 4]
