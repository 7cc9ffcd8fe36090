"""Engine: the simulated run loop and its per-sample records."""

from adaptsamp.engine.records import RunRecord, SampleRow
from adaptsamp.engine.seeding import derive_seed, generator
from adaptsamp.engine.simulation import RunSetup, Simulation

__all__ = [
    "RunRecord",
    "RunSetup",
    "SampleRow",
    "Simulation",
    "derive_seed",
    "generator",
]
