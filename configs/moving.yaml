# A drifting access point: the source moves 4 m along x and 8 m along y over the
# 500 s battery (0.008, 0.016 m/s), and the map is the spatio-temporal one
# (spatial kernel times a temporal kernel of learned timescale), which predicts
# the field as it is now. Each run's RMSE is against the field at its time.
# benchmarks/bench_moving.py compares it with the static map on the baselines'
# samples. 12 runs.
name: moving
seed: 2026
field:
  name: moving_wifi
  velocity: [0.008, 0.016]   # m/s
  duration_s: 500            # the battery's life: the source stops there
  path_loss_exponent: 3
  log_base: e
model:
  backend: {name: spatiotemporal, temporal: se, timescale: 300}
sweep:
  scenarios: [HT, RW]
  variants: [MaxVar, baseline]
  sources: [[1, 2], [4, 1], [2, 5]]
  trials: 1
