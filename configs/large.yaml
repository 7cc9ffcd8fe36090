# A large site: a 100 x 100 m area at 1 m (10,201 candidates), five UGVs in dynamic
# Voronoi cells, a battery of 19,500 s each (MaxVar: about 3,000 samples in all), one variant
# per kind: pure exploration, a mix, pure exploitation (3 runs).
# The map is exact up to 500 distinct points and a sparse GP on 900 inducing points
# (a 30 x 30 lattice, 3.4 m apart) beyond (backend auto), its hyperparameters learned
# from the collapsed bound of all the samples; they are re-learned every 100 samples, or
# at once when a measurement falls more than 4 standard deviations from the map's prediction.
# Posterior maps are kept every 100 samples (10,201 candidates x 8 bytes a sample).
name: large
seed: 2026
workspace: {x: [0, 100], y: [0, 100], spacing: 1}
field: {name: wifi, path_loss_exponent: 3, log_base: e}
model:
  refit_every: 100
  surprise_residual: 4
  backend: {name: auto, threshold: 500, inducing: 900, learn: bound}
record: {maps_every: 100}
scenarios:
  DVP:
    team:
      starts: [[20, 20], [80, 20], [50, 50], [20, 80], [80, 80]]
      battery_s: 19500
sweep:
  scenarios: [DVP]
  variants: [MaxVar, Alpha0.25, MaxMean]
  sources: [[30, 60]]
  trials: 1
