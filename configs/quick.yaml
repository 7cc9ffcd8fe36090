# A first look: every scenario x every variant, source in the middle, one trial (28 runs).
name: quick
seed: 2026
field:
  name: wifi
  path_loss_exponent: 3
  log_base: e
sweep:
  scenarios: [HT, RW, FVP, DVP]
  variants: [MaxMean, Alpha0.75, Alpha0.5, Alpha0.25, MaxVar, MaxVarMaxMean, baseline]
  sources: [[4, 7]]
  trials: 1
