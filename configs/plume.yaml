# A gas leak from two sources (plugin adaptsamp-plume): a steady Gaussian plume in a
# wind blowing up the workspace. The localisation table reports each source
# (found_0_pct, found_1_pct) and both (all_found_pct). 8 runs.
name: plume
seed: 2026
field:
  name: plume
  sources: [[2, 2], [6, 6]]
  release_rates: [2.0, 1.5]   # g/s
  wind_direction_deg: 90      # blowing towards +y
  wind_speed: 1.0             # m/s
  dispersion_y: [0.4, 0.9]    # sigma_y = 0.4 (x + x0)^0.9
  dispersion_z: [0.3, 0.85]
  background: 0.1             # g/m^3
  noise_variance: 0.01
acquisition:
  scale: minmax
  threshold: 0.02
sweep:
  scenarios: [RW, DVP]
  variants: [MaxMean, Alpha0.5, MaxVar, baseline]
  trials: 1
