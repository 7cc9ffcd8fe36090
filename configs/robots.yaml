# Unequal robots (plugin adaptsamp-robots): a UAV that accelerates and pays for hovering,
# and three ground robots on a 1 m lattice at three speeds, each owning a share of the
# workspace that follows its speed (weighted Voronoi cells, recomputed at every request).
# 6 runs.
name: robots
seed: 2026
field: {name: wifi, path_loss_exponent: 3, log_base: e}
scenarios:
  RW:
    team:
      motion: trapezoidal
      speed: 3.6                # m/s cruise
      acceleration: 1.5         # m/s^2, and the same braking
      cost: hover_energy        # 1.5 kg quadrotor: about 142 W hovering
      capacity_j: 70000
  DVP:
    team:
      motion: grid              # Manhattan legs along the lattice
      speed: [0.5, 0.8, 1.2]
      cell: 1.0
    partition: {name: weighted_voronoi, by: speed}
sweep:
  scenarios: [RW, DVP]
  variants: [Alpha0.5, MaxVar, baseline]
  sources: [[4, 7]]
  trials: 1
