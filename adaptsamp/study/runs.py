"""Expanding a study into runs, and building and executing one run from its spec."""

from __future__ import annotations

import hashlib
import json
from typing import Any

import pandas as pd
import torch
from pydantic import BaseModel, ConfigDict, ValidationError
from threadpoolctl import threadpool_limits

from adaptsamp.acquisition import VARIANTS, AcquisitionSettings
from adaptsamp.engine import RunSetup, Simulation, derive_seed
from adaptsamp.engine.simulation import MapFactory
from adaptsamp.fields import FIELDS
from adaptsamp.models import FitSettings, GPMap
from adaptsamp.robots import UAV, UGVS, RobotSpec
from adaptsamp.scenarios import SCENARIOS
from adaptsamp.study.config import (
    AcquisitionConfig,
    FieldConfig,
    ModelConfig,
    Point,
    StudyConfig,
    TeamConfig,
    WorkspaceConfig,
)
from adaptsamp.study.errors import ConfigError, from_validation_error
from adaptsamp.workspace import Workspace

#: Default teams of the study's scenarios (SPEC 5), when a config names none.
DEFAULT_TEAMS: dict[str, list[RobotSpec]] = {
    "HT": [UAV],
    "RW": [UAV],
    "FVP": list(UGVS),
    "DVP": list(UGVS),
}


class RunSpec(BaseModel):
    """Everything that defines one run, fully resolved; its hash is the ``run_id``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    study: str
    scenario: str
    variant: str
    source: Point | None
    trial: int
    seed: int
    workspace: WorkspaceConfig
    field: FieldConfig
    model: ModelConfig
    acquisition: AcquisitionConfig
    scenario_options: dict[str, Any]
    robots: list[dict[str, Any]]

    @property
    def run_id(self) -> str:
        """A stable 16-hex-digit id: the hash of the resolved spec and seed."""
        payload = json.dumps(self.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    def info(self) -> dict[str, Any]:
        """Run-level columns repeated on every row of the run's table."""
        sx, sy = self.source if self.source is not None else (float("nan"), float("nan"))
        return {
            "run_id": self.run_id,
            "scenario": self.scenario,
            "variant": self.variant,
            "source_x": float(sx),
            "source_y": float(sy),
            "trial": self.trial,
            "seed": self.seed,
        }


def _team(name: str, team: TeamConfig | None) -> list[dict[str, Any]]:
    if team is None:
        return [vars(r) | {"start": list(r.start)} for r in DEFAULT_TEAMS.get(name, [UAV])]
    speeds, batteries, times = (team.per_robot(k) for k in ("speed", "battery_s", "sample_time_s"))
    return [
        {
            "start": list(p),
            "speed": speeds[i],
            "battery_s": batteries[i],
            "sample_time_s": times[i],
            "motion": team.motion,
            "cost": team.cost,
            "name": f"robot{i}",
            "motion_options": {},
            "cost_options": {},
        }
        for i, p in enumerate(team.starts)
    ]


def _field_for(study: StudyConfig, scenario: str, source: Point | None) -> FieldConfig:
    merged = study.field.model_dump()
    override = study.scenarios.get(scenario)
    if override is not None and override.field:
        merged.update(override.field)
    if source is not None:
        merged["source"] = list(source)
    try:
        return FieldConfig.model_validate(merged)
    except ValidationError as err:
        raise from_validation_error(err, prefix=f"scenarios.{scenario}.field") from None


def expand(study: StudyConfig) -> list[RunSpec]:
    """The fixed list of runs a study describes, in sweep order.

    Seeds come from (study seed, scenario, source, trial), never the variant,
    so all variants of one cell share their random-walk start and noise stream
    (common random numbers, SPEC 8).
    """
    runs = []
    sources: list[Point | None] = [*study.sweep.sources] if study.sweep.sources else [None]
    for scenario in study.sweep.scenarios:
        sc = study.scenarios.get(scenario)
        team = _team(scenario, sc.team if sc else None)
        for i, robot in enumerate(team):
            if not study.workspace.contains(tuple(robot["start"])):
                where = f"scenarios.{scenario}.team.starts[{i}]"
                raise ConfigError(f"{where}: {robot['start']} is outside the workspace")
        for source in sources:
            field = _field_for(study, scenario, source)
            for trial in range(study.sweep.trials):
                seed = derive_seed(study.seed, scenario, source, trial)
                for variant in study.sweep.variants:
                    runs.append(
                        RunSpec(
                            study=study.name,
                            scenario=scenario,
                            variant=variant,
                            source=source,
                            trial=trial,
                            seed=seed,
                            workspace=study.workspace,
                            field=field,
                            model=(sc.model if sc and sc.model else study.model),
                            acquisition=(
                                sc.acquisition if sc and sc.acquisition else study.acquisition
                            ),
                            scenario_options=sc.options if sc else {},
                            robots=team,
                        )
                    )
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ConfigError("sweep: two runs resolve to the same settings (duplicate sources?)")
    return runs


def build(spec: RunSpec, map_factory: MapFactory = GPMap) -> Simulation:
    """The simulation of one run, its components taken from the registries.

    Raises:
        ConfigError: If a component rejects its options (the message names it).
    """
    ws = Workspace(spec.workspace.x, spec.workspace.y, spec.workspace.spacing)
    try:
        field = FIELDS.build(spec.field.name, bounds=ws.bounds, **spec.field.options)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"field: {err}") from None
    robots = [RobotSpec(**{**r, "start": tuple(r["start"])}) for r in spec.robots]
    try:
        scenario = SCENARIOS.build(
            spec.scenario, bounds=ws.bounds, robots=robots, **spec.scenario_options
        )
    except (TypeError, ValueError) as err:
        raise ConfigError(f"scenarios.{spec.scenario}: {err}") from None
    # ModelConfig's keys are FitSettings' own, but for priors -> use_priors.
    fit = FitSettings(use_priors=spec.model.priors, **spec.model.model_dump(exclude={"priors"}))
    acq = AcquisitionSettings(scale=spec.acquisition.scale, threshold=spec.acquisition.threshold)
    variant = VARIANTS.build(spec.variant, settings=acq)
    setup = RunSetup(field, ws, scenario, spec.variant, fit, spec.seed)
    return Simulation(setup, variant, map_factory)


def check(runs: list[RunSpec]) -> None:
    """Build one run of every (scenario, source) so bad options fail before any run starts.

    Raises:
        ConfigError: The first component that rejects its options.
    """
    seen: set[tuple[str, Point | None]] = set()
    for spec in runs:
        key = (spec.scenario, spec.source)
        if key not in seen:
            seen.add(key)
            try:
                build(spec)
            except ConfigError:
                raise
            except Exception as err:  # an option no schema types, e.g. a scenario's
                raise ConfigError(
                    f"scenarios.{spec.scenario}: cannot build a run ({type(err).__name__}: {err})"
                ) from None


def execute(spec: RunSpec, map_factory: MapFactory = GPMap) -> pd.DataFrame:
    """Run one run on one thread (bit-for-bit whatever the pool) -> its sample table."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpool_limits(1):
            record = build(spec, map_factory).run()
    finally:
        torch.set_num_threads(threads)
    record.info = spec.info()
    return record.to_frame()
