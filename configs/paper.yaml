# The main study (docs/method.md §8): HT, RW, FVP, DVP x 7 variants x 5 sources x 5 trials =
# 700 runs. Path-loss exponent n = 3 with the natural log, as the study writes it; the
# information function on the raw mean (dBm) and variance (dBm^2). Teams, batteries and
# openings are the defaults of §5-6: UAV 3.6 m/s, 2.15 s/sample from (4.5, 0); three UGVs
# 0.8 m/s, 3.2 s/sample from (3, 2), (3, 10), (7, 7); 500 s batteries; a 6 x 6 sweep (HT),
# 15 random-walk samples (RW) or 5 per robot (FVP, DVP).
# The choices the study leaves open (§9), stated: the variance of a measurement y = f +
# noise for the score and MaxVarMaxMean's threshold (the reference code base's variance),
# the data mean as prior mean, hyperparameters learned with the weak hyperpriors on
# standardised outcomes after every sample, ties to the lowest candidate index, DVP cells
# from the robots' current positions, a robot's own position a candidate.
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
  variance: y
  ties: lowest_index
  revisit: true
model:
  priors: true
  refit_every: 1
  backend: {name: fast, mean: data, units: standardised, hyperparameters: learned, start: botorch}
scenarios:
  DVP:
    partition: {name: voronoi, generator: position}
sweep:
  scenarios: [HT, RW, FVP, DVP]
  variants: [MaxMean, Alpha0.75, Alpha0.5, Alpha0.25, MaxVar, MaxVarMaxMean, baseline]
  sources: [[4, 7], [0, 0], [9, 0], [0, 14], [9, 14]]
  trials: 5
