"""Engine: the simulated run loop and its per-sample records."""

from adaptsamp.engine.records import MapSnapshot, RunRecord, SampleRow
from adaptsamp.engine.seeding import derive_seed, generator
from adaptsamp.engine.simulation import RunSetup, Simulation

__all__ = [
    "MapSnapshot",
    "RunRecord",
    "RunSetup",
    "SampleRow",
    "Simulation",
    "derive_seed",
    "generator",
]
