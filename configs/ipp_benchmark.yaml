# The adaptive informative-path-planning task as a study: one robot on the unit square
# plans a path of a given length from (0, 0) to (1, 1), measuring every 0.2 of path,
# on a roadmap of 400 random nodes (plus the start and the end, each joined to its 20
# nearest), over a field of 8 to 12 random Gaussian bumps scaled to a maximum of 1.
# The map is a Matern-3/2 GP with fixed hyperparameters (lengthscale 0.45, signal
# variance 1, noise-free measurements) and a zero prior mean; every planner maximises
# the reduction of the interest area's covariance trace (InterestTrace), and the task's
# metric is that trace (the posterior variance summed over the points of the 30 x 30
# grid whose mean + std >= 0.4) at the end of the budget.
# benchmarks/bench_ipp.py sweeps it over budgets, bump instances (field.instance),
# planners and seeds (the seed draws the roadmap):
#   python benchmarks/bench_ipp.py --out results/ipp
name: ipp-benchmark
seed: 2017
workspace: {x: [0, 1], y: [0, 1], spacing: 0.034482758620689655}   # 1/29: the 30 x 30 grid
field: {name: bumps, instance: 0}          # noise-free (variance 1e-10), maximum 1
model:
  kernel: {name: matern, nu: 1.5}
  backend:
    mean: zero
    units: raw
    hyperparameters: {lengthscale: 0.45, outputscale: 1, noise: 1.0e-10}
scenarios:
  RW:
    opening: start                         # one measurement where the robot starts
    team: {starts: [[0, 0]], speed: 1, sample_time_s: 0.1, battery_s: 100000}
planning:
  graph: {name: roadmap, nodes: 400, neighbors: 20}
  sensing: {every_m: 0.2}
  budget: {distance_m: 8, end: [1, 1]}
sweep:
  scenarios: [RW]
  variants: [InterestTrace]                # what a path's measurements take off the metric
  planners: [greedy]
  trials: 3                                # seeds
