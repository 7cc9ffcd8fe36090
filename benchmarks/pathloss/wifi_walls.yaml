# Wi-Fi behind walls (benchmarks/bench_pathloss.py): the access point at (4, 7) in the
# 9 x 14 m workspace, three drywall walls of 3 to 4 dB; the UAV random-walks 15 samples (RW),
# then explores (MaxVar), exactly 50 samples in all (1 J a measurement, nothing to fly), so
# that every run of either map reaches the sample its RMSE is read at. The map: a
# SingleTaskGP refitted after every sample (backend botorch) with a learned constant prior
# mean; the benchmark sets mean: path_loss for its rival.
name: wifi_walls
seed: 2026
field:
  name: wifi_walls
  path_loss_exponent: 3
  log_base: e
  noise_variance: 0.65
  walls:
    - {from: [0, 10], to: [6, 10], loss_db: 3}
    - {from: [7, 0], to: [7, 9], loss_db: 3}
    - {from: [2, 3], to: [5, 3], loss_db: 4}
model:
  # The default kernel, the squared exponential, for both maps (`--set
  # 'model.kernel={name: matern, nu: 2.5}'` for a Matern one; docs/benchmarks.md).
  backend: {name: botorch, mean: constant}
scenarios:
  RW:
    team: {cost: energy, capacity_j: 50, j_per_sample: 1}
sweep:
  scenarios: [RW]
  variants: [MaxVar]
  sources: [[4, 7]]
  trials: 10
