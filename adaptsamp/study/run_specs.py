"""Expanding a study into runs, and building and executing one run from its spec."""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING, Any

import torch
from pydantic import BaseModel, ConfigDict, ValidationError
from threadpoolctl import threadpool_limits

from adaptsamp.acquisition import VARIANTS
from adaptsamp.config.errors import ConfigError, from_validation_error
from adaptsamp.config.schema import (
    ModelConfig,
    Point,
    RecordConfig,
    RunConfig,
    StudyConfig,
    WorkspaceConfig,
)
from adaptsamp.engine import RunRecord, RunSetup, Simulation, derive_seed
from adaptsamp.engine.limits import RunLimits
from adaptsamp.fields import FIELDS
from adaptsamp.models import BackendOptionError, MapFactory, ModelSettings, backend_factory
from adaptsamp.registry import Component
from adaptsamp.robots import RobotSpec
from adaptsamp.scenarios import Scenario

if TYPE_CHECKING:
    import pandas as pd

#: Changes whenever a change of the code would change a run's results: it is part of
#: every run's id, so a study directory is never resumed with runs of older code.
ALGORITHM_VERSION = 3  # 3: run files gain the valid column, their run id and row count


class RunSpec(BaseModel):
    """Everything that defines one run, fully resolved; its hash is the ``run_id``."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    study: str
    scenario: str
    variant: Component
    source: Point | None
    trial: int
    seed: int
    workspace: WorkspaceConfig
    field: Component
    model: ModelConfig
    team: tuple[RobotSpec, ...]
    opening: Component
    partition: Component | None
    record: RecordConfig = RecordConfig()
    run: RunConfig = RunConfig()

    @property
    def run_id(self) -> str:
        """A stable 16-hex-digit id of what makes the run's results.

        It hashes the run's settings that differ from the defaults (so a new
        option with a default changes no id), its seed, and
        :data:`ALGORITHM_VERSION` (so results of older code are never reused).
        The study's name is not part of it.
        """
        payload = json.dumps(
            {"algorithm": ALGORITHM_VERSION, **self.identity()}, sort_keys=True, default=str
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    def identity(self) -> dict[str, Any]:
        """What the run id hashes: every setting that differs from its default."""
        dump = self.model_dump(mode="json", exclude_defaults=True, exclude={"study"})
        dump["variant"] = _plain_component(self.variant, with_label=False)
        dump["field"] = _plain_component(self.field)
        dump["opening"] = _plain_component(self.opening)
        dump["partition"] = _plain_component(self.partition)
        dump["team"] = [_robot_identity(r) for r in self.team]
        return dump

    def info(self) -> dict[str, Any]:
        """Run-level columns repeated on every row of the run's table."""
        sx, sy = self.source if self.source is not None else (float("nan"), float("nan"))
        return {
            "run_id": self.run_id,
            "scenario": self.scenario,
            "variant": self.variant.title,
            "source_x": float(sx),
            "source_y": float(sy),
            "trial": self.trial,
            "seed": self.seed,
        }

    def scenario_setup(self) -> Scenario:
        """The run's scenario: its team, opening and partition."""
        return Scenario(self.scenario, self.team, self.opening, self.partition)


def _plain_component(c: Component | None, with_label: bool = True) -> Any:
    if c is None:
        return None
    plain = c.to_config()
    if not with_label and isinstance(plain, dict):
        plain.pop("label", None)
        if set(plain) == {"name"}:
            plain = plain["name"]
    return plain


def _robot_identity(robot: RobotSpec) -> dict[str, Any]:
    return {
        "start": list(robot.start),
        "sample_time_s": robot.sample_time_s,
        "motion": _plain_component(robot.motion),
        "cost": _plain_component(robot.cost),
    }


def expand(study: StudyConfig) -> list[RunSpec]:
    """The fixed list of runs a study describes, in sweep order.

    Seeds come from (study seed, scenario, source, trial), never the variant,
    so all variants of one cell share their random-walk start and noise stream
    (common random numbers).

    Raises:
        ConfigError: If a run's field lacks a required option (e.g. the source).
    """
    runs, places = [], []
    sources: list[Point | None] = [*study.sweep.sources] if study.sweep.sources else [None]
    for scenario in study.sweep.scenarios:
        setup = study.setup(scenario)
        variants = [study.variant(v, setup.acquisition) for v in study.sweep.variants]
        for s, source in enumerate(sources):
            field = _field_for(setup.field, source, scenario, study)
            for trial in range(study.sweep.trials):
                seed = derive_seed(study.seed, scenario, source, trial)
                for v, variant in enumerate(variants):
                    places.append((v, s))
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
                            model=setup.model,
                            team=setup.scenario.team,
                            opening=setup.scenario.opening,
                            partition=setup.scenario.partition,
                            record=study.record,
                            run=study.run,
                        )
                    )
    _distinct(runs, places)
    return runs


def _distinct(runs: list[RunSpec], places: list[tuple[int, int]]) -> None:
    """Refuse a sweep two of whose runs are one run: a variant or a source given twice.

    Args:
        runs: The sweep's runs.
        places: ``(variant index, source index)`` of each run in the sweep.
    """
    first: dict[str, tuple[int, int]] = {}
    for run, (v, s) in zip(runs, places, strict=True):
        v0, s0 = first.setdefault(run.run_id, (v, s))
        if v0 != v:
            raise ConfigError(
                f"sweep.variants[{v}]: the same variant as sweep.variants[{v0}] (labels "
                "aside): its runs would be the same runs"
            )
        if s0 != s:
            raise ConfigError(f"sweep.sources[{s}]: the same point as sweep.sources[{s0}]")


def _field_for(
    field: Component, source: Point | None, scenario: str, study: StudyConfig
) -> Component:
    """The field of the runs with ``source``: the sweep's source set, every option checked."""
    options = dict(field.options)
    if source is not None:
        options["source"] = list(source)
    where = (
        f"scenarios.{scenario}.field"
        if scenario in study.scenarios and (study.scenarios[scenario].field is not None)
        else "field"
    )
    try:
        return FIELDS.component({"name": field.name, **options})
    except ValidationError as err:
        missing = [e for e in err.errors() if e["type"] == "missing"]
        if any(e["loc"] == ("source",) for e in missing) and source is None:
            raise ConfigError(
                f"{where}.source: the {field.name} field needs a source; "
                "set sweep.sources or field.source"
            ) from None
        raise from_validation_error(err, prefix=where) from None


def model_setup(model: ModelConfig) -> tuple[ModelSettings, MapFactory]:
    """The ``model:`` section as the map's settings and its backend with options bound."""
    return model.settings(), backend_factory(model.backend)


def build(
    spec: RunSpec, map_factory: MapFactory | None = None, model_key: str = "model"
) -> Simulation:
    """The simulation of one run, its components taken from the registries.

    Args:
        spec: The run.
        map_factory: A map backend to use instead of the one ``spec.model``
            names (a benchmark's reference loop, say); it gets the same settings.
        model_key: Where the config sets the run's model, for messages
            (``scenarios.RW.model`` for a scenario's own).

    Raises:
        ConfigError: If a component rejects its options (the message names it).
    """
    ws = spec.workspace.grid()
    try:
        field = FIELDS.build(spec.field, bounds=ws.bounds)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"field ({spec.field.name}): {err}") from None
    settings, configured = model_setup(spec.model)
    try:
        variant = VARIANTS.build(spec.variant)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"sweep.variants ({spec.variant.title}): {err}") from None
    limits = RunLimits(spec.run.max_samples, spec.run.max_time_s)
    setup = RunSetup(
        field,
        ws,
        spec.scenario_setup(),
        spec.variant.title,
        settings,
        spec.seed,
        spec.record.maps_every,
        limits,
        spec.run.on_bad_measurement,
    )
    try:
        return Simulation(setup, variant, map_factory or configured)
    except BackendOptionError as err:
        raise ConfigError(f"{model_key}.backend.{err.option}: {err.message}") from None
    except (TypeError, ValueError) as err:
        raise ConfigError(f"scenarios.{spec.scenario}: cannot set up a run ({err})") from None


def _probe_field(spec: RunSpec, key: str) -> None:
    """Refuse a field whose formula fails at the workspace's corners on options valid
    alone (``reference_distance: 1e308`` overflows its free-space term).

    Raises:
        ConfigError: Naming the field's key.
    """
    bounds = spec.workspace.grid().bounds
    try:
        field = FIELDS.build(spec.field, bounds=bounds)
    except Exception:  # options the field itself refuses: said in its words by build()
        return
    try:
        field.evaluate_true(bounds)
    except (ArithmeticError, ValueError) as err:
        raise ConfigError(
            f"{key}: the {spec.field.name} field cannot compute its values with these "
            f"options ({err}); check their magnitudes"
        ) from None


def check(runs: list[RunSpec], study: StudyConfig | None = None) -> None:
    """Build one run of every (scenario, source), and every variant, so that bad options
    fail before any run starts.

    Args:
        runs: The study's runs.
        study: Their config, to name a scenario's own keys (``scenarios.RW.model``).

    Raises:
        ConfigError: The first component that rejects its options.
    """
    seen: set[tuple[str, Point | None]] = set()
    variants: set[str] = set()
    for spec in runs:
        key = (spec.scenario, spec.source)
        try:
            if key not in seen:
                seen.add(key)
                own = study.scenarios.get(spec.scenario) if study is not None else None
                at = f"scenarios.{spec.scenario}"
                _probe_field(spec, f"{at}.field" if own and own.field else "field")
                build(spec, model_key=f"{at}.model" if own and own.model else "model")
            elif spec.variant.title not in variants:
                VARIANTS.build(spec.variant)
        except ConfigError:
            raise
        except Exception as err:  # a component's own check that no type expresses
            raise ConfigError(
                f"scenarios.{spec.scenario}: cannot build a run ({type(err).__name__}: {err})"
            ) from None
        variants.add(spec.variant.title)


def simulate(spec: RunSpec, map_factory: MapFactory | None = None) -> RunRecord:
    """Run one run on one thread (bit-for-bit whatever the pool) -> its record (rows, maps)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpool_limits(1):
            record = build(spec, map_factory).run()
    finally:
        torch.set_num_threads(threads)
    record.info = spec.info()
    return record


def execute(spec: RunSpec, map_factory: MapFactory | None = None) -> pd.DataFrame:
    """Run one run on one thread -> its sample table (see :func:`simulate`)."""
    return simulate(spec, map_factory).to_frame()
