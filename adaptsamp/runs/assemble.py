"""Assembling a resolved run: its components built from the registries, ready to run.

:func:`assemble` builds what a :class:`~adaptsamp.runs.spec.RunSpec` names (the
workspace's candidates, the team's scenario, the variant, the map backend with its
settings and, for a simulation, the field); :func:`build` makes the simulation of a run
from them, :class:`adaptsamp.Session` a robot's session, and :func:`map_for` the map the
recorded-data tools fit. Every component's refusal of its options is a
:class:`~adaptsamp.config.errors.ConfigError` naming its key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch

from adaptsamp.acquisition import VARIANTS
from adaptsamp.config.errors import ConfigError, key_path
from adaptsamp.config.schema import ModelConfig, Point, StudyConfig
from adaptsamp.engine import RunRecord, RunSetup, Simulation
from adaptsamp.engine.limits import RunLimits
from adaptsamp.engine.threads import one_thread
from adaptsamp.fields import FIELDS, Field
from adaptsamp.graphs import DEFAULT_GRAPH, GRAPHS, MotionGraph
from adaptsamp.located import LocatedError
from adaptsamp.models import (
    BackendOptionError,
    FieldMap,
    MapFactory,
    ModelSettings,
    backend_factory,
)
from adaptsamp.registry import Component
from adaptsamp.runs.spec import RunSpec
from adaptsamp.scenarios import Scenario
from adaptsamp.workspace import DTYPE, Workspace

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True)
class RunParts:
    """The built components of one run.

    Args:
        workspace: The workspace and its candidates.
        scenario: The team, its opening and its partition.
        variant: The information function's variant, built.
        settings: What every map backend shares (priors, refit schedule).
        map_factory: The map backend with its options bound.
        field: The simulated field, or None for a run that measures the world.
        graph: The graph the robots move on, or None on the reference study's one
            greedy step over a workspace without obstacles.
    """

    workspace: Workspace
    scenario: Scenario
    variant: Any
    settings: ModelSettings
    map_factory: MapFactory
    field: Field | None
    graph: MotionGraph | None = None


def model_setup(model: ModelConfig) -> tuple[ModelSettings, MapFactory]:
    """The ``model:`` section as the map's settings and its backend with options bound."""
    return model.settings(), backend_factory(model.backend)


def assemble(
    spec: RunSpec,
    map_factory: MapFactory | None = None,
    *,
    simulated: bool = True,
    variant_key: str = "sweep.variants ({title})",
    planning_key: tuple[str | int, ...] = ("planning",),
) -> RunParts:
    """Build the components ``spec`` names.

    Args:
        spec: The run.
        map_factory: A map backend to use instead of the one ``spec.model``
            names (a benchmark's reference loop, say); it gets the same settings.
        simulated: Build the simulated field too (a session's robot measures the world).
        variant_key: How a message names the variant (``{title}`` is its title).
        planning_key: Where the config sets the run's planning block, for messages.

    Raises:
        ConfigError: If a component rejects its options (the message names it).
    """
    ws = spec.workspace.grid()
    field = None
    if simulated:
        try:
            field = FIELDS.build(spec.field, bounds=ws.bounds)
        except LocatedError as err:  # the field's own check, at the option it names
            raise ConfigError(err.under("field")) from None
        except (TypeError, ValueError) as err:  # the field's own check of its options
            own = LocatedError(
                ("field",), str(err), spec.field.to_config(), component=spec.field.name
            )
            raise ConfigError(own) from None
    settings, configured = model_setup(spec.model)
    try:
        variant = VARIANTS.build(spec.variant)
    except (TypeError, ValueError) as err:
        where = variant_key.format(title=spec.variant.title)
        raise ConfigError(f"{where}: {err}") from None
    scenario = spec.scenario_setup()
    graph = run_graph(spec, ws, scenario, planning_key)
    return RunParts(ws, scenario, variant, settings, map_factory or configured, field, graph)


def run_graph(
    spec: RunSpec,
    workspace: Workspace,
    scenario: Scenario,
    planning_key: tuple[str | int, ...] = ("planning",),
) -> MotionGraph | None:
    """The graph ``spec``'s robots move on: the planning block's (the workspace's grid
    unless it names one), built on the free space, the robots' starts, the end and the
    run's seed; None on the reference study's one greedy step in a workspace without
    obstacles.

    Args:
        spec: The run.
        workspace: Its workspace, built.
        scenario: Its scenario, built.
        planning_key: Where the config sets the run's planning block, for messages.

    Raises:
        ConfigError: At the planning block's ``graph``, if the graph cannot be built or
            holds no route from a start to the end.
    """
    free = spec.workspace.free_space()
    planning = scenario.planning
    if planning.reference and free is None:
        return None
    component = planning.graph or Component(DEFAULT_GRAPH)
    budget = planning.budget
    end = None if budget is None or budget.end is None else torch.tensor(budget.end, dtype=DTYPE)
    starts = torch.tensor([r.start for r in spec.team], dtype=DTYPE)
    try:
        return GRAPHS.build(
            component,
            bounds=workspace.bounds,
            candidates=workspace.candidates(),
            free=free,
            starts=starts,
            end=end,
            seed=spec.seed,
        )
    except (TypeError, ValueError) as err:
        message = f"{component.name}: {err}"
        where = (*planning_key, "graph")
        raise ConfigError(LocatedError(where, message, component.to_config())) from None


def build(
    spec: RunSpec,
    map_factory: MapFactory | None = None,
    model_key: str | tuple[str | int, ...] = ("model",),
    planning_key: tuple[str | int, ...] = ("planning",),
) -> Simulation:
    """The simulation of one run, its components taken from the registries.

    Args:
        spec: The run.
        map_factory: A map backend to use instead of the one ``spec.model``
            names (a benchmark's reference loop, say); it gets the same settings.
        model_key: The key path where the config sets the run's model, for messages
            (``("scenarios", "RW", "model")`` for a scenario's own; or dotted text).
        planning_key: The key path where the config sets the run's planning block.

    Raises:
        ConfigError: If a component rejects its options (the message names it).
    """
    parts = assemble(spec, map_factory, planning_key=planning_key)
    assert parts.field is not None
    limits = RunLimits(spec.run.max_samples, spec.run.max_time_s)
    setup = RunSetup(
        parts.field,
        parts.workspace,
        parts.scenario,
        spec.label,
        parts.settings,
        spec.seed,
        spec.record.maps_every,
        limits,
        spec.run.on_bad_measurement,
        parts.graph,
    )
    try:
        return Simulation(setup, parts.variant, parts.map_factory)
    except BackendOptionError as err:  # located at its option under the model's backend
        raise ConfigError(err.under(*key_path(model_key), "backend")) from None
    except (TypeError, ValueError) as err:
        where = ("scenarios", spec.scenario)
        raise ConfigError(LocatedError(where, f"cannot set up a run ({err})")) from None


def map_for(model: ModelConfig, workspace: Workspace, model_key: str = "model") -> FieldMap:
    """The empty map ``model`` describes over ``workspace``'s candidates.

    Args:
        model: The ``model:`` section (backend, its options, the shared settings).
        workspace: Where the map is: its bounds and candidates.
        model_key: Where the config sets it, for messages.

    Raises:
        ConfigError: If the backend rejects its options (the message names the key).
    """
    settings, factory = model_setup(model)
    try:
        return factory(
            bounds=workspace.bounds, candidates=workspace.candidates(), settings=settings
        )
    except BackendOptionError as err:  # located at its option under the model's backend
        raise ConfigError(err.under(*key_path(model_key), "backend")) from None


def _probe_field(spec: RunSpec, key: tuple[str, ...]) -> None:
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
        message = (
            f"the {spec.field.name} field cannot compute its values with these "
            f"options ({err}); check their magnitudes"
        )
        raise ConfigError(LocatedError(key, message, spec.field.to_config())) from None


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
                at = ("scenarios", spec.scenario)
                _probe_field(spec, (*at, "field") if own and own.field else ("field",))
                build(
                    spec,
                    model_key=(*at, "model") if own and own.model else ("model",),
                    planning_key=(*at, "planning") if own and own.planning else ("planning",),
                )
            elif spec.variant.title not in variants:
                VARIANTS.build(spec.variant)
        except ConfigError:
            raise
        except Exception as err:  # a component's own check that no type expresses
            message = f"cannot build a run ({type(err).__name__}: {err})"
            raise ConfigError(LocatedError(("scenarios", spec.scenario), message)) from None
        variants.add(spec.variant.title)


def simulate(spec: RunSpec, map_factory: MapFactory | None = None) -> RunRecord:
    """Run one run on one thread (bit-for-bit whatever the pool) -> its record (rows, maps)."""
    with one_thread():
        record = build(spec, map_factory).run()
    record.info = {**spec.info(), **record.planning}
    return record


def execute(spec: RunSpec, map_factory: MapFactory | None = None) -> pd.DataFrame:
    """Run one run on one thread -> its sample table (see :func:`simulate`)."""
    return simulate(spec, map_factory).to_frame()
