# Terrain: find the summit of a real elevation map (the Jacksboro fault DEM, plugin
# adaptsamp-terrain). One UAV, sweep-first and random-walk-first; 10 runs.
name: terrain
seed: 2026
field:
  name: dem
  row: 276          # the window's north-west DEM cell ...
  col: 205
  rows: 43          # ... and its size: 3 DEM cells per metre of the 9 m x 14 m workspace
  cols: 28
  vertical_scale: 1.0
  noise_variance: 4.0
acquisition:
  scale: minmax     # elevations (m) and their variances (m^2) on one footing
  threshold: 400.0  # MaxVarMaxMean turns to MaxMean below this mean variance (m^2)
sweep:
  scenarios: [HT, RW]
  variants: [MaxMean, Alpha0.5, MaxVar, MaxVarMaxMean, baseline]
  trials: 1
