"""Engine: the ask/tell session of a team, the simulated run loop that drives it, and its
per-sample records."""

from adaptsamp.engine.records import MapSnapshot, RunRecord, SampleRow
from adaptsamp.engine.seeding import derive_seed, generator
from adaptsamp.engine.session import Session, SessionError
from adaptsamp.engine.simulation import RunSetup, Simulation

__all__ = [
    "MapSnapshot",
    "RunRecord",
    "RunSetup",
    "SampleRow",
    "Session",
    "SessionError",
    "Simulation",
    "derive_seed",
    "generator",
]
