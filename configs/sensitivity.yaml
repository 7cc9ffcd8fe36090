# The sensitivity study's base: the paper study with every choice at its default, at one trial
# per source -- HT, RW, FVP, DVP x 7 variants x 5 sources = 140 runs (configs/paper.yaml is its
# y-var setting at five trials). Every setting of the
# open modelling choices runs this study with that setting's keys on top (and its n = 2
# repeat, `--set field.path_loss_exponent=2 --set sweep.scenarios=[HT, RW]`: 70 runs):
#   python benchmarks/fidelity/sweep.py --out results/sensitivity
# lists the settings, runs them at --jobs 1 and prints the table of which of the study's
# findings hold under which (docs/method.md, "Fidelity to the reference study").
# One trial per source instead of five keeps the whole sweep near 20 minutes on two cores
# (17 settings x 210 runs in 1110 s, measured on a shared machine).
name: sensitivity
seed: 2026
field:
  name: wifi
  path_loss_exponent: 3
  log_base: e
  noise_variance: 0.65
acquisition:
  scale: raw
  threshold: 5.0
  variance: f
  ties: lowest_index
  revisit: true
model:
  priors: true
  backend: {name: fast, mean: data, units: standardised, hyperparameters: learned, start: botorch}
scenarios:
  DVP:
    partition: {name: voronoi, generator: position}
sweep:
  scenarios: [HT, RW, FVP, DVP]
  variants: [MaxMean, Alpha0.75, Alpha0.5, Alpha0.25, MaxVar, MaxVarMaxMean, baseline]
  sources: [[4, 7], [0, 0], [9, 0], [0, 14], [9, 14]]
  trials: 1
record:
  maps_every: 1000
