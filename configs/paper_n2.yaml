# The repeat of the single-robot study with path-loss exponent n = 2 (docs/method.md §8):
# HT, RW x 7 variants x 5 sources x 5 trials = 350 runs. Everything else as paper.yaml,
# its open choices (§9) included; the same seed, so each cell shares its random walk and
# noise stream with paper.yaml's.
name: paper-n2
seed: 2026
field:
  name: wifi
  path_loss_exponent: 2
  log_base: e
  noise_variance: 0.65
acquisition:
  scale: raw
  threshold: 5.0
  variance: y
  ties: lowest_index
  revisit: true
model:
  priors: true
  refit_every: 1
  backend: {name: fast, mean: data, units: standardised, hyperparameters: learned, start: botorch}
sweep:
  scenarios: [HT, RW]
  variants: [MaxMean, Alpha0.75, Alpha0.5, Alpha0.25, MaxVar, MaxVarMaxMean, baseline]
  sources: [[4, 7], [0, 0], [9, 0], [0, 14], [9, 14]]
  trials: 5
