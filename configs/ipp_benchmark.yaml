# The adaptive informative-path-planning benchmark as a study: one robot on the unit
# square plans a path of a given length from (0, 0) to (1, 1), measuring every 0.1 m
# of it, over a field of random Gaussian bumps; the task's metric is the posterior
# variance summed over the area of interest (mean + std >= 0.4) of the 30 x 30 grid.
# benchmarks/bench_ipp.py sweeps it over budgets, bump instances (field.instance),
# planners and seeds:
#   python benchmarks/bench_ipp.py --out results/ipp
name: ipp-benchmark
seed: 2017
workspace: {x: [0, 1], y: [0, 1], spacing: 0.034482758620689655}   # 1/29: the 30 x 30 grid
field: {name: bumps, instance: 0}          # noise-free (variance 1e-10), maximum 1
model:
  # A squared-exponential map with fixed hyperparameters: the lengthscale is the
  # maximum-likelihood one of bump instances 100 to 105 (0.127 to 0.146), the prior
  # standard deviation 1, so that all of the square is of interest before any
  # measurement.
  backend:
    mean: zero
    units: raw
    hyperparameters: {lengthscale: 0.13, outputscale: 1, noise: 1.0e-6}
scenarios:
  RW:
    opening: start                         # one measurement where the robot starts
    team: {starts: [[0, 0]], speed: 1, sample_time_s: 0.1, battery_s: 100000}
planning:
  sensing: {every_m: 0.1}
  budget: {distance_m: 8, end: [1, 1]}
sweep:
  scenarios: [RW]
  variants: [InterestTrace]                # what a path's measurements take off the metric
  planners: [greedy]
  trials: 3                                # seeds
