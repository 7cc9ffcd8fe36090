"""Engine: the ask/tell session of a team, the simulated run loop that drives it, and its
per-sample records."""

from adaptsamp.deprecation import renamed
from adaptsamp.engine.run_record import MapSnapshot, RunRecord, SampleRow
from adaptsamp.engine.seeding import derive_seed, generator
from adaptsamp.engine.simulation import RunSetup, Simulation
from adaptsamp.engine.team_session import SessionError, TeamSession

__all__ = [
    "MapSnapshot",
    "RunRecord",
    "RunSetup",
    "SampleRow",
    "SessionError",
    "Simulation",
    "TeamSession",
    "derive_seed",
    "generator",
]

__getattr__ = renamed(__name__, {"Session": "adaptsamp.engine.team_session.TeamSession"})
