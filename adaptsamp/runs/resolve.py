"""Resolving a config's runs: a study's sweep, or one (scenario, variant, seed) of it.

:func:`resolve` is the one step from a study config to a run: the scenario's team,
opening and partition, its field and map, the variant with the acquisition block's
options, and the seed, as a :class:`~adaptsamp.runs.spec.RunSpec`. The simulation
expands the sweep with it (:func:`expand`); :class:`adaptsamp.Session` resolves the one
run a robot drives.
"""

from __future__ import annotations

from pydantic import ValidationError

from adaptsamp.acquisition import VARIANTS
from adaptsamp.config.errors import ConfigError, from_validation_error
from adaptsamp.config.schema import PlanningConfig, Point, ScenarioSetup, StudyConfig
from adaptsamp.engine import derive_seed
from adaptsamp.fields import FIELDS
from adaptsamp.located import LocatedError
from adaptsamp.planners import PLANNERS
from adaptsamp.registry import Component, UnknownNameError
from adaptsamp.runs.spec import RunSpec
from adaptsamp.scenarios import SCENARIOS


def resolve(
    study: StudyConfig,
    scenario: str | None = None,
    variant: str | Component | None = None,
    *,
    seed: int | None = None,
    source: Point | None = None,
    trial: int = 0,
    simulated: bool = True,
    planner: str | Component | None = None,
) -> RunSpec:
    """The run of ``scenario`` and ``variant`` of ``study``, every component resolved.

    Args:
        study: The study config.
        scenario: A scenario name; default: the sweep's only one.
        variant: A variant's title in the sweep, any variant name, or a component;
            default: the sweep's only one.
        seed: The run's seed; default: the one the study derives for (scenario,
            source, trial), as its sweep does.
        source: The field's source (a sweep's point); default: the field's own.
        trial: The trial, for the derived seed.
        simulated: Whether the run measures a simulated field, whose options must then
            be complete (a robot measuring the world needs no source).
        planner: A planner's title in the sweep, any planner name, or a component;
            default: the sweep's only one, else the planning block's.

    Raises:
        ConfigError: One line naming the key (or the argument) that is wrong.
    """
    name = choose_scenario(study, scenario)
    setup = study.setup(name)
    chosen = variant if isinstance(variant, Component) else choose_variant(study, variant)
    if seed is None:
        seed = derive_seed(study.seed, name, source, trial)
    elif isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"seed: must be a whole number, got {seed!r}")
    field = field_for(setup.field, source, name, study) if simulated else setup.field
    labelled = study.variant(chosen, setup.acquisition)
    planning = _planning(setup, choose_planner(study, planner))
    return _spec(study, name, setup, labelled, field, source, trial, seed, planning)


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
        planners: list[Component | None] = (
            [*study.sweep.planners] if study.sweep.planners else [None]
        )
        plannings = [_planning(setup, p) for p in planners]
        for s, source in enumerate(sources):
            field = field_for(setup.field, source, scenario, study)
            for trial in range(study.sweep.trials):
                seed = derive_seed(study.seed, scenario, source, trial)
                for p, planning in enumerate(plannings):
                    for v, variant in enumerate(variants):
                        places.append((v, s, p))
                        run = (variant, field, source, trial, seed, planning)
                        runs.append(_spec(study, scenario, setup, *run))
    _distinct(runs, places)
    return runs


def _spec(
    study: StudyConfig,
    scenario: str,
    setup: ScenarioSetup,
    variant: Component,
    field: Component,
    source: Point | None,
    trial: int,
    seed: int,
    planning: PlanningConfig | None = None,
) -> RunSpec:
    return RunSpec(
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
        planning=planning,
    )


def _planning(setup: ScenarioSetup, planner: Component | None) -> PlanningConfig | None:
    """The run's planning block with ``planner`` in it; None for the reference study's
    (the default block and no planner named), so its runs keep their ids and columns."""
    if planner is None:
        return None if setup.planning == PlanningConfig() else setup.planning
    return setup.planning.model_copy(update={"planner": planner})


def choose_planner(study: StudyConfig, given: str | Component | None) -> Component | None:
    """The sweep's planner titled ``given``, else the planner named so; the sweep's only
    one if None (None if the sweep names none).

    Raises:
        ConfigError: At ``planner``, if ``given`` is neither, or the sweep has several
            and none is named.
    """
    specs = study.sweep.planners or []
    if isinstance(given, Component):
        return given
    if given is None:
        if len(specs) > 1:
            titles = ", ".join(p.title for p in specs)
            raise ConfigError(
                f"planner: the config sweeps {len(specs)} planners ({titles}); name one"
            )
        return specs[0] if specs else None
    for spec in specs:
        if spec.title == given:
            return spec
    if given in PLANNERS:
        return Component(given)
    raise ConfigError(
        f"planner: {given!r} is neither a planner of the sweep nor a planner name "
        f"({', '.join(PLANNERS.names())})"
    )


def choose_scenario(study: StudyConfig, given: str | None) -> str:
    """``given``, a registered scenario, or the sweep's only scenario if None.

    Raises:
        ConfigError: At ``scenario``, if the name is unknown or the sweep has several.
    """
    names = study.sweep.scenarios
    if given is None:
        if len(names) != 1:
            raise ConfigError(
                f"scenario: the config sweeps {len(names)} scenarios ({', '.join(names)}); "
                "name one (--scenario)"
            )
        return names[0]
    if not isinstance(given, str) or given not in SCENARIOS:
        raise ConfigError(
            f"scenario: {UnknownNameError('scenario', str(given), SCENARIOS.names())}"
        )
    return given


def choose_variant(study: StudyConfig, given: str | None) -> Component:
    """The sweep's variant titled ``given``, else the variant named so, else the sweep's only.

    Raises:
        ConfigError: At ``variant``, if it is neither or the sweep has several.
    """
    specs = study.sweep.variants
    titles = [v.title for v in specs]
    if given is None:
        if len(specs) != 1:
            raise ConfigError(
                f"variant: the config sweeps {len(specs)} variants ({', '.join(titles)}); "
                "name one (--variant)"
            )
        return specs[0]
    if given in titles:
        return specs[titles.index(given)]
    if isinstance(given, str) and given in VARIANTS:
        return VARIANTS.component(given)
    raise ConfigError(
        f"variant: {given!r} is neither a variant of the sweep ({', '.join(titles)}) nor a "
        f"variant name ({', '.join(VARIANTS.names())})"
    )


def _distinct(runs: list[RunSpec], places: list[tuple[int, int, int]]) -> None:
    """Refuse a sweep two of whose runs are one run: a variant, a source or a planner
    given twice.

    Args:
        runs: The sweep's runs.
        places: ``(variant index, source index, planner index)`` of each run in the sweep.
    """
    first: dict[str, tuple[int, int, int]] = {}
    for run, (v, s, p) in zip(runs, places, strict=True):
        v0, s0, p0 = first.setdefault(run.run_id, (v, s, p))
        if p0 != p:
            message = (
                f"the same planner as sweep.planners[{p0}] (labels aside): its runs would be "
                "the same runs"
            )
            raise ConfigError(LocatedError(("sweep", "planners", p), message))
        if v0 != v:
            message = (
                f"the same variant as sweep.variants[{v0}] (labels aside): its runs would be "
                "the same runs"
            )
            raise ConfigError(LocatedError(("sweep", "variants", v), message))
        if s0 != s:
            message = f"the same point as sweep.sources[{s0}]"
            raise ConfigError(LocatedError(("sweep", "sources", s), message, run.source))


def field_for(
    field: Component, source: Point | None, scenario: str, study: StudyConfig
) -> Component:
    """The field of the runs with ``source``: the sweep's source set, every option checked."""
    options = dict(field.options)
    if source is not None:
        options["source"] = list(source)
    where: tuple[str, ...] = (
        ("scenarios", scenario, "field")
        if scenario in study.scenarios and (study.scenarios[scenario].field is not None)
        else ("field",)
    )
    try:
        return FIELDS.component({"name": field.name, **options})
    except ValidationError as err:
        missing = [e for e in err.errors() if e["type"] == "missing"]
        if any(e["loc"] == ("source",) for e in missing) and source is None:
            message = f"the {field.name} field needs a source; set sweep.sources or field.source"
            raise ConfigError(LocatedError((*where, "source"), message)) from None
        raise from_validation_error(err, prefix=where) from None
