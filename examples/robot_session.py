"""A robot's session by hand: ask for waypoints, tell measurements, save, reboot, go on."""

import tempfile
from pathlib import Path

import torch

from adaptsamp import Session
from adaptsamp.fields import WiFiPathLoss

config = {
    "name": "robot",
    "seed": 4,
    "sweep": {"scenarios": ["RW"], "variants": ["MaxVarMaxMean"]},
}
session = Session.from_config(config)
world = WiFiPathLoss(session.workspace.bounds, source=(4.0, 7.0))  # stands in for the robot's
noise = torch.Generator().manual_seed(0)


def measure_at(target: torch.Tensor) -> float:
    return float(world(target, generator=noise))


with tempfile.TemporaryDirectory() as tmp:
    state = Path(tmp) / "robot.session"
    for step in range(30):
        target = session.ask(robot=0)
        session.tell(0, float(target[0]), float(target[1]), measure_at(target))
        if step == 19:  # the robot reboots: the state file has everything
            session.save(state)
            session = Session.load(state)
    mean, variance = session.map()
truth = world.evaluate_true(session.candidates)
rmse = float((mean - truth).pow(2).mean().sqrt())
best = session.candidates[int(mean.argmax())].tolist()
print(f"{session.num_samples} samples, RMSE {rmse:.2f} dBm, strongest signal mapped at {best}")
