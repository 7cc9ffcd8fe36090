# Which map fits real terrain: one UAV maps a window of the Jacksboro fault DEM (ridges west
# of the fault, a flat valley floor east of it) with MaxVar and Alpha0.25, 300 samples each
# (the 6 x 6 sweep first). The window (91 x 91 DEM cells, 3 cells a metre of the 30 m x 30 m
# workspace, 961 candidates) is the one whose 4 x 4 blocks' mean slopes differ most among
# the DEM's windows of that size (benchmarks/bench_models.py --choose-windows): chosen from
# the DEM alone, before any map was fitted. 2 runs.
#
# One model per study: change it with --set, e.g.
#   adaptsamp run configs/models.yaml --out out/se
#   adaptsamp run configs/models.yaml --out out/matern52 --set 'model.kernel={name: matern, nu: 2.5}'
# benchmarks/bench_models.py runs this study for every model of its table, on each dataset.
name: models
seed: 2026
workspace: {x: [0, 30], y: [0, 30], spacing: 1}
field:
  name: terrain
  dataset: jacksboro
  row: 105              # the window's north-west DEM cell ...
  col: 165
  rows: 91              # ... and its size
  cols: 91
  noise_variance: 1.0   # a 1 m standard deviation
model:
  kernel: se
  # kernel: {name: matern, nu: 2.5}
  # kernel: {name: rational_quadratic}
  # kernel: {name: matern, nu: 2.5, ard: true}    # a length scale per axis
  # kernel: {name: gibbs}                          # non-stationary: the length scale varies
  # kernel: {name: attentive}                      # non-stationary: length scales mixed by place
acquisition:
  scale: minmax         # elevations (m) and their variances (m^2) on one footing
scenarios:
  HT:
    team:
      starts: [[15, 0]]
      cost: energy      # 1 J a measurement and nothing to fly: exactly 300 samples
      capacity_j: 300
      j_per_sample: 1
record: {maps_every: 50}
sweep:
  scenarios: [HT]
  variants: [MaxVar, Alpha0.25]
  trials: 1
