"""The YAML schema of a study: shared settings, per-scenario changes, and the sweep.

Every component is named the same way: a string (``MaxVar``) or a mapping
(``{name: UCB, beta: 4.0}``), its options checked against the factory's
signature (:mod:`adaptsamp.registry`). Where a config changes a default
component (a scenario's opening or partition, the field of one scenario), a
mapping without ``name`` keeps the component and changes its options.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Annotated, Any, Literal

import torch
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    ValidationInfo,
    create_model,
    field_validator,
    model_validator,
)

from adaptsamp.acquisition import STUDY_VARIANTS, VARIANTS, Scale, Ties, Variance, VariantSpec
from adaptsamp.config.errors import dotted
from adaptsamp.fields import FIELDS
from adaptsamp.geo.config import BoxOption, SiteOption, site_workspace, with_site
from adaptsamp.graphs import DEFAULT_GRAPH, GRAPHS, FreeSpace, Sensing, obstacle_polygons
from adaptsamp.located import MISSING, ORIGIN, LocatedError
from adaptsamp.models import (
    MAP_BACKENDS,
    BackendOptionError,
    ModelSettings,
    backend_factory,
    kernel_refusal,
)
from adaptsamp.options import (
    Count,
    Distance,
    Duration,
    Integer,
    Point,
    PositiveMagnitude,
    Switch,
)
from adaptsamp.partition import PARTITIONS
from adaptsamp.planners import DEFAULT_PLANNER, PLANNERS
from adaptsamp.registry import (
    Component,
    ComponentOf,
    DynamicSchema,
    Registry,
    UnknownNameError,
    line_error,
    options_model,
    patch_json_schema,
)
from adaptsamp.robots import Team, override_team
from adaptsamp.robots.team import team_json_schema
from adaptsamp.scenarios import OPENINGS, SCENARIOS, PathBudget, PathPlanning, Replan, Scenario
from adaptsamp.workspace import Workspace

#: Bounds on what a config may ask for, checked before anything is allocated.
MAX_CANDIDATES = 1_000_000
#: The most runs a study may have: the sweep is expanded, and each run's id hashed, when
#: it is read, which must take seconds (the paper study has 700).
MAX_RUNS = 20_000
#: The most problems of one kind reported from a long list (30,000 copies of a source).
MAX_ERRORS = 20

#: A study's seed: a whole number in [-2**63, 2**63) (every run's seed is derived from it).
StudySeed = Annotated[Integer, Field(ge=-(2**63), lt=2**63)]

#: The field a mapping without ``name`` means.
DEFAULT_FIELD = "wifi"

#: The map backend a mapping without ``name`` means.
DEFAULT_BACKEND = "fast"

#: The validation context's key of the paths left out of a broken config (see
#: :func:`adaptsamp.config.loading.parse_study`).
REPAIRED = "repaired"


def _repaired_paths(info: ValidationInfo) -> frozenset[tuple[Any, ...]]:
    context = info.context if isinstance(info.context, Mapping) else {}
    return frozenset(context.get(REPAIRED, ()))


def _under(repaired: frozenset[tuple[Any, ...]], *prefix: Any) -> bool:
    """Whether a path of ``repaired`` lies at or under ``prefix``."""
    return any(path[: len(prefix)] == prefix for path in repaired)


FieldSpec = Annotated[Component, ComponentOf(FIELDS, default=DEFAULT_FIELD, partial=True)]
#: A graph as a config names it: ``grid`` or ``{name: roadmap, nodes: 400}``.
GraphSpec = Annotated[Component, ComponentOf(GRAPHS, default=DEFAULT_GRAPH)]
#: A planner as a config names it: ``greedy`` or ``{name: lookahead, depth: 3}``.
PlannerSpec = Annotated[Component, ComponentOf(PLANNERS, default=DEFAULT_PLANNER)]
BackendSpec = Annotated[Component, ComponentOf(MAP_BACKENDS, default=DEFAULT_BACKEND)]


class Strict(BaseModel):
    """Base of every config block: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


#: ``workspace.obstacles``: polygons the robots go around (left out of a dump when unset).
ObstaclesOption = Annotated[
    list[list[Point]] | None,
    Field(
        exclude_if=lambda v: v is None,
        description="obstacles: a list of polygons, each a list of [x, y] vertices in metres "
        "inside the workspace; the free space is the workspace minus their union",
    ),
]


class WorkspaceConfig(Strict):
    """The rectangle and the candidate grid spacing (metres), and the obstacles in it."""

    x: Point = (0.0, 9.0)
    y: Point = (0.0, 14.0)
    spacing: Distance = 1.0
    site: SiteOption = None
    bbox: BoxOption = None
    obstacles: ObstaclesOption = None

    @model_validator(mode="before")
    @classmethod
    def _site(cls, data: Any) -> Any:
        return with_site(data)  # a site (adaptsamp.geo.config) sets x and y to its extent

    @field_validator("x", "y")
    @classmethod
    def _ordered(cls, v: Point) -> Point:
        if not v[0] < v[1]:
            raise ValueError(f"must be [low, high] with low < high, got {list(v)}")
        return v

    @model_validator(mode="after")
    def _grid(self, info: ValidationInfo) -> WorkspaceConfig:
        if _under(_repaired_paths(info), "workspace"):
            return self  # x, y or spacing was left out of a broken config: its default is not
        side = min(self.x[1] - self.x[0], self.y[1] - self.y[0])
        if self.spacing > side:
            raise _error(("spacing",), f"must be at most the workspace's shorter side ({side:g} m)")
        # Counted in floats first: a spacing of 1e-300 gives more points than an int holds.
        nx = (self.x[1] - self.x[0]) / self.spacing + 1
        ny = (self.y[1] - self.y[0]) / self.spacing + 1
        if not nx * ny <= MAX_CANDIDATES + 1e-6 * MAX_CANDIDATES:
            raise _error(("spacing",), f"gives more than {MAX_CANDIDATES:,} candidates")
        if self.num_candidates() > MAX_CANDIDATES:
            raise _error(
                ("spacing",),
                f"gives {self.num_candidates():,} candidates, more than {MAX_CANDIDATES:,}",
            )
        try:
            self.free_space()
        except LocatedError as err:  # an obstacle (or one of its vertices) that is wrong
            raise _error(("obstacles", *err.path), err.message) from None
        except ValueError as err:  # obstacles that leave no free space
            raise _error(("obstacles",), str(err)) from None
        return self

    def free_space(self) -> FreeSpace | None:
        """Where robots may go when ``obstacles`` is given: the rectangle, or the site's
        polygon (its holes obstacles), minus the obstacles; None without ``obstacles``
        (a workspace moved on as before: straight legs between its candidates).

        Raises:
            LocatedError: At the obstacle (and vertex) that is wrong, under ``obstacles``.
            ValueError: If the obstacles cover the whole workspace.
        """
        if self.obstacles is None:
            return None
        workspace = self.grid()
        site = getattr(workspace, "site", None)
        rings = tuple(tuple(tuple(p) for p in ring) for ring in self.obstacles)
        return _free_space(workspace, site, rings)

    def point_problem(self, p: Point) -> str | None:
        """What is wrong with ``p`` as a robot's position: outside the workspace, inside an
        obstacle; None if it is free."""
        if not self.contains(p):
            return _outside(p)
        free = self.free_space()
        k = None if free is None else free.blocking(p)
        return None if k is None else f"{list(p)} is inside workspace.obstacles[{k}]"

    def num_candidates(self) -> int:
        """How many grid points the candidate set has."""
        nx = int(round((self.x[1] - self.x[0]) / self.spacing)) + 1
        ny = int(round((self.y[1] - self.y[0]) / self.spacing)) + 1
        return nx * ny

    def grid(self) -> Workspace:
        """The workspace and its candidates."""
        if self.site is not None or self.bbox is not None:
            return site_workspace(self.site or self.bbox, self.spacing)  # type: ignore[no-any-return]
        return Workspace(self.x, self.y, self.spacing)

    def contains(self, p: Point) -> bool:
        """Whether point ``p`` lies in the rectangle (boundary included), or the site."""
        if self.site is not None or self.bbox is not None:
            return bool(self.grid().contains(torch.tensor([p], dtype=torch.float64))[0])
        return self.x[0] <= p[0] <= self.x[1] and self.y[0] <= p[1] <= self.y[1]


@lru_cache(maxsize=8)
def _free_space(workspace: Workspace, site: Any, rings: tuple[tuple[Point, ...], ...]) -> FreeSpace:
    """The free space of ``workspace`` (of ``site``, if any) and its obstacles (built once:
    a config asks for it at each of its checks)."""
    bounds = workspace.bounds
    region = None if site is None else site.polygon
    return FreeSpace(bounds, obstacle_polygons(rings, bounds), region)


#: The ``model:`` key of each :class:`~adaptsamp.models.ModelSettings` parameter the
#: config names otherwise (every other key is the parameter's name).
SETTINGS_KEYS = {"use_priors": "priors"}


def settings_options(settings: type[ModelSettings] = ModelSettings) -> type[Strict]:
    """The map settings' keys of ``model:``: the config model of ``settings``' signature
    (its types, defaults and descriptions), as a component's options come from its
    factory's, keyed as :data:`SETTINGS_KEYS` says."""
    fields = options_model("model", "settings", settings, (), {}).model_fields
    keyed = {SETTINGS_KEYS.get(k, k): (f.annotation, f) for k, f in fields.items()}
    model: type[Strict] = create_model(  # type: ignore[call-overload]
        "ModelSettingsConfig", __base__=Strict, **keyed
    )
    return model


class ModelConfig(settings_options()):  # type: ignore[misc]
    """How the GP map learns: what every backend shares (the keys of
    :class:`adaptsamp.models.ModelSettings`: ``priors``, ``refit_every``,
    ``surprise_residual``, ``surprise_loss``) and the map backend with its own
    options (``backend: fast`` or ``{name: sparse, inducing: 400}``; a mapping
    without ``name`` changes the fast backend's options). The kernel
    (``kernel``) is one of the settings, checked against the backend here."""

    backend: BackendSpec = Component(DEFAULT_BACKEND)

    @model_validator(mode="after")
    def _kernel_for_backend(self) -> ModelConfig:
        refusal = kernel_refusal(self.backend, self.settings().map_kernel)
        if refusal is not None:
            raise _error(("kernel",), refusal)
        return self

    def settings(self) -> ModelSettings:
        """The map's settings these keys give."""
        keys = {v: k for k, v in SETTINGS_KEYS.items()}
        values = self.model_dump(exclude={"backend"})
        return ModelSettings(**{keys.get(k, k): v for k, v in values.items()})


class AcquisitionConfig(Strict):
    """Options given to every variant that takes them (unset: each variant's own default):
    the information function's ``scale`` and ``variance`` (``f`` or ``y``),
    MaxVarMaxMean's ``threshold``, and the tie rule and own-position rule every
    variant takes (``ties``, ``revisit``: :class:`adaptsamp.acquisition.Selection`)."""

    scale: Scale | None = None
    threshold: PositiveMagnitude | None = None
    variance: Variance | None = None
    ties: Ties | None = None
    revisit: Switch | None = None

    def given(self) -> dict[str, Any]:
        """The options this block sets."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class RunConfig(Strict):
    """How every run treats its edges: the guard on its length, and bad measurements.

    ``max_samples`` and ``max_time_s`` bound each robot of a run; unset, they
    are what its cost model can pay for (for the time budget: ``battery_s /
    sample_time_s`` measurements and ``battery_s`` seconds). A run about to go
    past one fails, saying which (``max_samples`` at most 100,000, ``max_time_s``
    at most 1e6 s). A NaN or infinite measurement fails the run
    (``on_bad_measurement: fail``), or is recorded with ``valid`` false and
    left out of the map (``skip``).
    """

    max_samples: Count | None = None
    max_time_s: Duration | None = None
    on_bad_measurement: Literal["fail", "skip"] = "fail"


class SensingConfig(Strict):
    """Where robots measure along their paths (:class:`adaptsamp.graphs.Sensing`):
    ``every_m`` metres of path, the distance since the last measurement carried across
    waypoints; unset, at each waypoint only (the reference study's)."""

    every_m: Distance | None = None


class BudgetConfig(Strict):
    """The path budget every robot plans against: ``distance_m`` metres of path after its
    opening, and ``end``, the point every run of a robot must end at (optional)."""

    distance_m: Distance
    end: Point | None = None


class PlanningConfig(Strict):
    """How robots plan once their opening is over (:class:`adaptsamp.scenarios.PathPlanning`):
    the ``planner`` (``greedy``, the reference study's one step, unless set), the
    ``graph`` they move on (unset: the workspace's candidates, straight legs), where
    they measure (``sensing``), their path ``budget`` and when they plan again
    (``replan``: at each ``waypoint``, at the first waypoint after a ``measurement``, or once
    the whole ``path`` is travelled)."""

    planner: PlannerSpec = Component(DEFAULT_PLANNER)
    graph: GraphSpec | None = None
    sensing: SensingConfig = SensingConfig()
    budget: BudgetConfig | None = None
    replan: Replan = "waypoint"

    def planning(self, planner: Component | None = None) -> PathPlanning:
        """The scenario's planning these keys give (``planner`` instead of the block's)."""
        budget = None
        if self.budget is not None:
            end = None if self.budget.end is None else tuple(self.budget.end)
            budget = PathBudget(self.budget.distance_m, end)  # type: ignore[arg-type]
        return PathPlanning(
            planner=planner or self.planner,
            graph=self.graph,
            sensing=Sensing(self.sensing.every_m),
            budget=budget,
            replan=self.replan,
        )


def _openings() -> dict[str, Any]:
    return patch_json_schema(OPENINGS)


def _partitions() -> dict[str, Any]:
    return patch_json_schema(PARTITIONS)


def _fields() -> dict[str, Any]:
    return patch_json_schema(FIELDS)


class ScenarioConfig(Strict):
    """Changes to one scenario: its team, opening and partition, and the shared settings
    (field, model, acquisition) for its runs alone."""

    team: Annotated[dict[str, Any] | None, DynamicSchema(team_json_schema)] = None
    opening: Annotated[str | dict[str, Any] | None, DynamicSchema(_openings)] = None
    partition: Annotated[str | dict[str, Any] | None, DynamicSchema(_partitions)] = None
    field: Annotated[dict[str, Any] | None, DynamicSchema(_fields)] = None
    model: ModelConfig | None = None
    acquisition: AcquisitionConfig | None = None
    planning: PlanningConfig | None = None


def _known_scenario(name: str) -> str:
    return _known(SCENARIOS, name)


#: A scenario's name, checked against the registry item by item (the message names the item).
ScenarioName = Annotated[str, AfterValidator(_known_scenario)]


class SweepConfig(Strict):
    """The study design: scenarios x variants x sources x trials."""

    scenarios: list[ScenarioName] = Field(min_length=1)
    variants: list[VariantSpec] = Field(
        default_factory=lambda: [Component(n) for n in STUDY_VARIANTS], min_length=1
    )
    sources: list[Point] | None = Field(default=None, min_length=1)
    trials: Count = 1
    planners: list[PlannerSpec] | None = Field(default=None, min_length=1)

    @field_validator("planners")
    @classmethod
    def _planners(cls, v: list[Component] | None) -> list[Component] | None:
        if v is not None:
            _unique([c.title for c in v], hint="give each a label: {name: ..., label: ...}")
        return v

    @field_validator("scenarios")
    @classmethod
    def _scenarios(cls, v: list[str]) -> list[str]:
        _unique(v)
        return v

    @field_validator("variants")
    @classmethod
    def _variants(cls, v: list[Component]) -> list[Component]:
        _unique([c.title for c in v], hint="give each a label: {name: ..., label: ...}")
        return v


@dataclass(frozen=True)
class ScenarioSetup:
    """Everything the runs of one scenario share, resolved from the config.

    Args:
        scenario: The scenario with its team, opening and partition.
        field: The field (its options may still lack the sweep's source).
        model: How the map learns.
        acquisition: Options for the variants that take them.
        planning: How its robots plan (the study's block, or the scenario's own).
    """

    scenario: Scenario
    field: Component
    model: ModelConfig
    acquisition: AcquisitionConfig
    planning: PlanningConfig = PlanningConfig()


class RecordConfig(Strict):
    """What a run keeps besides its per-sample rows: the posterior maps on the candidates.

    ``maps_every``: keep the map after every so many samples, at most 100,000 (and the last one
    always); 1, every sample, suits runs of the reference study's size. ``mcap``: also write
    each run's MCAP log, ``logs/<run_id>.mcap`` (:mod:`adaptsamp.mcap_log`).
    """

    maps_every: Count = 1
    mcap: StrictBool = False


class StudyConfig(Strict):
    """A whole study: what every run shares, and the sweep that expands into runs."""

    name: str = "study"
    seed: StudySeed = 0
    workspace: WorkspaceConfig = WorkspaceConfig()
    field: FieldSpec = Component(DEFAULT_FIELD)
    model: ModelConfig = ModelConfig()
    acquisition: AcquisitionConfig = AcquisitionConfig()
    run: RunConfig = RunConfig()
    scenarios: dict[str, ScenarioConfig] = Field(default_factory=dict)
    sweep: SweepConfig
    record: RecordConfig = RecordConfig()
    planning: PlanningConfig = PlanningConfig()

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> StudyConfig:
        repaired = _repaired_paths(info)
        errors: list[Any] = []
        for name in self.scenarios:
            if name not in SCENARIOS:
                unknown = UnknownNameError("scenario", name, SCENARIOS.names())
                errors.append(_line(("scenarios", name), str(unknown), name))
        for name in dict.fromkeys([*self.sweep.scenarios, *self.scenarios]):
            if name in SCENARIOS:
                errors.extend(self._setup(name, repaired)[1])
        inside = not _under(repaired, "workspace")  # a workspace found wrong checks nothing
        first: dict[tuple[float, float], int] = {}
        for i, p in enumerate(self.sweep.sources or []):
            if inside and not self.workspace.contains(p):
                errors.append(_line(("sweep", "sources", i), _outside(p), list(p)))
            # Found here, before the sweep is expanded: a copy's runs would be the same runs.
            j = first.setdefault((float(p[0]), float(p[1])), i)
            if j != i and len(errors) < MAX_ERRORS:
                errors.append(
                    _line(("sweep", "sources", i), f"the same point as sweep.sources[{j}]", list(p))
                )
        runs = len(self.sweep.scenarios) * len(self.sweep.variants) * self.sweep.trials
        runs *= len(self.sweep.sources or [None]) * len(self.sweep.planners or [None])
        if runs > MAX_RUNS:
            errors.append(_line(("sweep",), f"asks for {runs:,} runs, more than {MAX_RUNS:,}", ""))
        if errors:
            # A shared block's error is found once per scenario: say it once.
            unique = {(e["loc"], str(e["type"])): e for e in errors}
            raise ValidationError.from_exception_data("StudyConfig", list(unique.values()))
        return self

    def setup(self, name: str) -> ScenarioSetup:
        """The resolved scenario ``name`` and its shared settings.

        Raises:
            pydantic.ValidationError: Located at the config key that is wrong.
        """
        setup, errors = self._setup(name)
        if errors:
            raise ValidationError.from_exception_data("StudyConfig", errors)
        assert setup is not None
        return setup

    def _setup(
        self, name: str, repaired: frozenset[tuple[Any, ...]] = frozenset()
    ) -> tuple[ScenarioSetup | None, list[Any]]:
        """The resolved scenario ``name`` (None if it has errors) and every error of it.

        Args:
            name: A registered scenario.
            repaired: Key paths whose bad values were left out, so that the checks
                of the rest could run (see :func:`adaptsamp.config.loading.parse_study`):
                the checks that read them are skipped, not reported against defaults.
        """
        change = self.scenarios.get(name, ScenarioConfig())
        at = ("scenarios", name)
        errors: list[Any] = []
        default = SCENARIOS.build(name)
        team = _resolved(lambda: _team(default.team, change.team), (*at, "team"), errors)
        opening = _resolved(
            lambda: _patch(OPENINGS, default.opening, change.opening), (*at, "opening"), errors
        )
        partition = _resolved(
            lambda: _patch(PARTITIONS, default.partition, change.partition),
            (*at, "partition"),
            errors,
        )
        where = (*at, "field") if change.field is not None else ("field",)
        field = _resolved(lambda: _patch(FIELDS, self.field, change.field, True), where, errors)
        # What a check reads that was left out of a broken config: skip the check.
        geometry = not _under(repaired, "workspace")
        builds = geometry and not _under(repaired, *at, "team")
        patched = change.field is not None and "name" not in change.field
        field_known = not _under(repaired, *where) and not (
            (change.field is None or patched) and _under(repaired, "field")
        )
        if team is not None and builds:
            given = change.team is not None and "starts" in change.team
            for i, robot in enumerate(team):
                problem = self.workspace.point_problem(robot.start)
                if problem is not None:
                    start_at = (*at, "team", "starts", i)
                    if not given:
                        problem = f"the default team's start {problem}; set {dotted(start_at[:-1])}"
                    errors.append(_line(start_at, problem, list(robot.start)))
        if team is not None and builds:
            # A partition of starts outside the workspace says so again: built only if inside.
            inside = all(self.workspace.contains(r.start) for r in team)
            errors.extend(self._trial_build(at, team, opening, partition if inside else None))
        model = change.model or self.model
        model_at = (*at, "model") if change.model else ("model",)
        if geometry and not _under(repaired, *model_at):
            errors.extend(self._trial_map(model_at, model))
        if field is not None and field_known:
            if "source" in field.options and geometry:
                source = tuple(field.options["source"])
                if not self.workspace.contains(source):
                    errors.append(_line((*where, "source"), _outside(source), list(source)))
            if name in self.sweep.scenarios and not _under(repaired, "sweep", "sources"):
                errors.extend(self._field_sources(field))
        planning = change.planning or self.planning
        planning_at = (*at, "planning") if change.planning else ("planning",)
        if team is not None and builds and not _under(repaired, *planning_at):
            errors.extend(self._budget_errors(planning_at, planning, team))
        if errors or team is None or opening is None or field is None:
            return None, errors
        scenario = replace(
            default,
            team=team,
            opening=opening,
            partition=partition,
            planning=planning.planning(),
        )
        acquisition = change.acquisition or self.acquisition
        setup = ScenarioSetup(scenario, field, model, acquisition, planning)
        return setup, errors

    def _budget_errors(
        self, at: tuple[Any, ...], planning: PlanningConfig, team: Team
    ) -> list[Any]:
        """A path budget's end outside the workspace or inside an obstacle, or too short to
        reach it from a start."""
        budget = planning.budget
        if budget is None or budget.end is None:
            return []
        end = tuple(budget.end)
        problem = self.workspace.point_problem(end)  # type: ignore[arg-type]
        if problem is not None:
            return [_line((*at, "budget", "end"), problem, list(end))]
        errors = []
        for i, robot in enumerate(team):
            need = math.dist(robot.start, end)
            if need > budget.distance_m:
                message = (
                    f"{budget.distance_m:g} m cannot reach the end {list(end)} from robot {i}'s "
                    f"start {list(robot.start)} ({need:.6g} m in a straight line)"
                )
                errors.append(_line((*at, "budget", "distance_m"), message, budget.distance_m))
        return errors

    def _field_sources(self, field: Component) -> list[Any]:
        """The error of a sweep of sources for a field that takes no ``source``.

        (A field that needs a source and has none is refused when the runs are
        expanded: a session's config, whose world supplies the values, needs none.)
        """
        takes_source = "source" in FIELDS.entry(field.name).options.model_fields
        if self.sweep.sources and not takes_source:
            message = (
                f"the {field.name} field takes no source parameter, so the sweep cannot "
                "set one: leave sweep.sources out (the field's own options say where its "
                "sources are)"
            )
            return [_line(("sweep", "sources"), message, None)]
        return []

    def _trial_build(
        self, at: tuple[Any, ...], team: Team, opening: Component, partition: Component | None
    ) -> list[Any]:
        """Errors of the components' own checks that no option type expresses."""
        bounds = self.workspace.grid().bounds
        start = torch.tensor(team[0].start, dtype=torch.float64)
        builds: list[tuple[str, Component | None, Any]] = [
            (
                "opening",
                opening,
                lambda c: OPENINGS.build(c, bounds=bounds, start=start, baseline=False),
            ),
            ("partition", partition, lambda c: PARTITIONS.build(c, bounds=bounds, team=team)),
        ]
        errors = []
        for key, component, make in builds:
            if component is None:
                continue
            try:
                make(component)
            except (TypeError, ValueError) as err:
                errors.append(_line((*at, key), f"{component.name}: {err}", component.to_config()))
        return errors

    def _trial_map(self, at: tuple[Any, ...], model: ModelConfig) -> list[Any]:
        """The error of the map backend's own check of its options' combination, if any
        (located at the option it names), from a map built on the workspace's corners."""
        bounds = self.workspace.grid().bounds
        try:
            backend_factory(model.backend)(
                bounds=bounds, candidates=bounds, settings=model.settings()
            )
        except BackendOptionError:
            # Checked against the candidates, which these two corners are not: the run's
            # build makes that check on the real ones, at the same key, before any run.
            return []
        except LocatedError as err:  # options the backend cannot combine, at the one it names
            value = err.value
            if value is MISSING:
                value = model.backend.options.get(str(err.path[0])) if err.path else None
            ctx = {ORIGIN: err.origin}
            return [_line((*at, "backend", *err.path), err.message, value, ctx=ctx)]
        except UnknownNameError as err:  # a name among its options (a kernel's) is unknown
            return [_line((*at, "backend"), err.message, model.backend.to_config())]
        except (TypeError, ValueError, KeyError) as err:
            message = f"{model.backend.name}: {err}"
            return [_line((*at, "backend"), message, model.backend.to_config())]
        return []

    def variant(self, spec: Component, acquisition: AcquisitionConfig) -> Component:
        """``spec`` with the acquisition block's options it takes (and so do the variants it
        wraps, e.g. a travel-cost wrapper's ``inner``), labelled as the config has it."""
        shared = _shared_options(spec, acquisition.given())
        return Component(spec.name, shared.options, spec.title)


def _shared_options(spec: Component, given: Mapping[str, Any]) -> Component:
    """Variant ``spec`` with the options of ``given`` it takes and has not set itself,
    and so, recursively, every variant among its options."""
    entry = VARIANTS.entry(spec.name)
    fields = entry.options.model_fields
    resolved = entry.validate({**{k: v for k, v in given.items() if k in fields}, **spec.options})
    for key, value in resolved.items():
        names_a_variant = any(
            isinstance(m, ComponentOf) and m.registry is VARIANTS for m in fields[key].metadata
        )
        if names_a_variant and isinstance(value, Component):
            resolved[key] = _shared_options(value, given)
    return Component(spec.name, entry.minimal(resolved), spec.label)


def _team(default: Team, change: Mapping[str, Any] | None) -> Team:
    return tuple(default) if change is None else override_team(default, change)


def _patch(
    registry: Registry[Any],
    default: Component | None,
    change: str | Mapping[str, Any] | None,
    partial: bool = False,
) -> Component | None:
    """``default`` changed by a config value: a name or a mapping with ``name`` replaces it,
    a mapping without one changes its options."""
    if change is None:
        return default
    if isinstance(change, Mapping) and "name" not in change:
        if default is None:
            raise _error((), f"names no {registry.kind}: give its name")
        change = {**default.options, **change, "name": default.name}
    return registry.component(change, partial=partial)


def _resolved(make: Any, at: tuple[Any, ...], errors: list[Any]) -> Any:
    """``make()``, or None with its errors (located under ``at``) added to ``errors``."""
    try:
        return make()
    except ValidationError as err:
        errors.extend(_lines(err, at))
    except (KeyError, ValueError) as err:
        errors.append(_line(at, str(err).strip("'\""), None))
    return None


def _line(
    loc: tuple[Any, ...],
    message: str,
    value: Any,
    kind: str = "config",
    ctx: Mapping[str, Any] | None = None,
) -> Any:
    return line_error(loc, message, value, kind, ctx)


def _lines(err: ValidationError, at: tuple[Any, ...] = ()) -> list[Any]:
    return [
        _line((*at, *e["loc"]), e["msg"], e["input"], e["type"], e.get("ctx")) for e in err.errors()
    ]


def _error(loc: tuple[Any, ...], message: str) -> ValidationError:
    return ValidationError.from_exception_data("config", [_line(loc, message, None)])


def _outside(p: Any) -> str:
    return f"{list(p)} is outside the workspace"


def _unique(names: list[str], hint: str = "") -> None:
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"duplicate names: {', '.join(dup)}" + (f"; {hint}" if hint else ""))


def _known(registry: Registry[Any], name: str) -> str:
    if name not in registry:
        raise ValueError(str(UnknownNameError(registry.kind, name, registry.names())))
    return name
