# Acquisitions beyond the core (plugin adaptsamp-acquisitions), each beside the variant it
# builds on: TravelCost discounts Alpha0.25's information by the robot's travel
# (e^-0.2 per metre), qUCB scores a robot's target together with the targets the other
# robots are heading to. 16 runs.
name: acquisitions
seed: 2026
field: {name: wifi, path_loss_exponent: 3, log_base: e}
sweep:
  scenarios: [RW, DVP]
  variants:
    - Alpha0.25
    - {name: TravelCost, inner: Alpha0.25, per_metre: 0.2}
    - UCB
    - qUCB
  sources: [[4, 7]]
  trials: 2
