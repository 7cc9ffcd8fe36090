"""The run-level guard: the most samples and simulated time each robot of a run may take.

A robot's battery ends its run; the guard is what ends a run whose battery
would not (a cost model that never runs out, a leg that costs nothing). Each
robot's limits come from its cost model (for the time budget, ``battery_s /
sample_time_s`` measurements and ``battery_s`` seconds), or from the run's own
settings where they give them, and are never unbounded: a cost model that
states no bound gets :data:`FALLBACK_MAX_SAMPLES`. A robot about to go past
its limit stops the run with a :class:`RunLimitError` that says which limit
and where it came from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from adaptsamp.robots import RobotState

#: Samples per robot when neither the run's settings nor the cost model state a limit.
FALLBACK_MAX_SAMPLES = 100_000


class RunLimitError(RuntimeError):
    """A robot of a run was about to go past its limit of samples or simulated time."""


@dataclass(frozen=True)
class RunLimits:
    """Per-robot limits a run's settings impose (None: what the cost model states).

    Args:
        max_samples: The most measurements one robot may take.
        max_time_s: The latest simulated second a robot may measure at.
    """

    max_samples: int | None = None
    max_time_s: float | None = None


@dataclass(frozen=True)
class RobotLimit:
    """One robot's limits and where they come from (for the error that cites them).

    Args:
        max_samples: The most measurements it may take.
        max_time_s: The latest simulated second it may measure at.
        samples_from: Where ``max_samples`` comes from, in words.
        time_from: Where ``max_time_s`` comes from, in words.
    """

    max_samples: int
    max_time_s: float
    samples_from: str
    time_from: str

    @classmethod
    def of(cls, robot: RobotState, limits: RunLimits) -> RobotLimit:
        """The limits of ``robot``: the run's settings, else its cost model's, else the fallback."""
        model, sample_time = robot.battery.model, robot.spec.sample_time_s
        budget = f"its cost model {robot.spec.cost.name!r} ({model.budget:g} {model.unit})"
        most, longest = model.max_samples(sample_time), model.max_time_s(sample_time)
        if limits.max_samples is not None:
            samples, samples_from = limits.max_samples, "run.max_samples"
        elif most <= FALLBACK_MAX_SAMPLES:
            samples = int(most)
            samples_from = f"what {budget} can pay for at {sample_time:g} s a measurement"
        else:
            samples, samples_from = FALLBACK_MAX_SAMPLES, f"the fallback: {budget} states none"
        if limits.max_time_s is not None:
            time, time_from = float(limits.max_time_s), "run.max_time_s"
        elif math.isfinite(longest):
            time, time_from = longest, f"how long {budget} lasts"
        else:
            time, time_from = math.inf, "none stated"
        return cls(samples, time, samples_from, time_from)

    def check(self, robot: RobotState, finish_s: float) -> None:
        """Refuse ``robot``'s next measurement (finishing at ``finish_s``) past a limit.

        Raises:
            RunLimitError: Naming the robot, the limit and where it comes from.
        """
        if robot.samples + 1 > self.max_samples:
            raise RunLimitError(
                f"robot {robot.index} would take measurement {robot.samples + 1}, past its "
                f"limit of {self.max_samples} ({self.samples_from}); set run.max_samples "
                "to allow more"
            )
        if finish_s > self.max_time_s:
            raise RunLimitError(
                f"robot {robot.index} would measure at {finish_s:.6g} s, past its limit of "
                f"{self.max_time_s:.6g} s ({self.time_from}); set run.max_time_s to allow more"
            )
