"""Runs: one road from a config to a run, for the simulation, a robot's session and recorded data.

spec (:class:`RunSpec`, what defines one run; its hash is the run id) -> resolve
(a config and a scenario, variant and seed -> a spec; a study's sweep -> its specs)
-> assemble (a spec -> its built components; the simulation of a run; the map a
``model:`` section describes).
"""

from adaptsamp.runs.assemble import (
    RunParts,
    assemble,
    build,
    check,
    execute,
    map_for,
    model_setup,
    simulate,
)
from adaptsamp.runs.resolve import choose_scenario, choose_variant, expand, resolve
from adaptsamp.runs.spec import ALGORITHM_VERSION, RunSpec

__all__ = [
    "ALGORITHM_VERSION",
    "RunParts",
    "RunSpec",
    "assemble",
    "build",
    "check",
    "choose_scenario",
    "choose_variant",
    "execute",
    "expand",
    "map_for",
    "model_setup",
    "resolve",
    "simulate",
]
