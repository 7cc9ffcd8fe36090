# The main study of docs/method.md §8: HT, RW, FVP, DVP x 7 variants x 5 sources x 5 trials = 700 runs.
# Path-loss exponent n = 3 with the natural log, as the study writes it; the information
# function on raw mean (dBm) and variance (dBm^2). Teams, batteries, openings and GP
# fitting are the shipped docs/method.md §5-§6 defaults: UAV 3.6 m/s, 2.15 s/sample from (4.5, 0);
# three UGVs 0.8 m/s, 3.2 s/sample from (3, 2), (3, 10), (7, 7); 500 s batteries; a 6 x 6
# sweep (HT), 15 random-walk samples (RW) or 5 per robot (FVP, DVP).
name: paper
seed: 2026
field:
  name: wifi
  path_loss_exponent: 3
  log_base: e
  noise_variance: 0.65
acquisition:
  scale: raw
  threshold: 5.0
sweep:
  scenarios: [HT, RW, FVP, DVP]
  variants: [MaxMean, Alpha0.75, Alpha0.5, Alpha0.25, MaxVar, MaxVarMaxMean, baseline]
  sources: [[4, 7], [0, 0], [9, 0], [0, 14], [9, 14]]
  trials: 5
