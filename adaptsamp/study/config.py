"""The YAML schema of a study: shared settings, per-scenario overrides, and the sweep."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    field_validator,
    model_validator,
)

from adaptsamp.acquisition import STUDY_VARIANTS, VARIANTS
from adaptsamp.fields import FIELDS
from adaptsamp.registry import UnknownNameError
from adaptsamp.robots import COST_MODELS, MOTION_MODELS
from adaptsamp.scenarios import SCENARIOS

Point = tuple[float, float]


class Strict(BaseModel):
    """Base of every config block: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class WorkspaceConfig(Strict):
    """The rectangle and the candidate grid spacing (SPEC 1)."""

    x: Point = (0.0, 9.0)
    y: Point = (0.0, 14.0)
    spacing: PositiveFloat = 1.0

    @field_validator("x", "y")
    @classmethod
    def _ordered(cls, v: Point) -> Point:
        if not v[0] < v[1]:
            raise ValueError(f"must be [low, high] with low < high, got {list(v)}")
        return v

    def contains(self, p: Point) -> bool:
        """Whether point ``p`` lies in the rectangle (boundary included)."""
        return self.x[0] <= p[0] <= self.x[1] and self.y[0] <= p[1] <= self.y[1]


def _known_params(factory: Callable[..., Any], skip: set[str]) -> list[str]:
    sig = inspect.signature(factory)
    return [n for n in sig.parameters if n not in skip]


def _check_options(
    kind: str, factory: Callable[..., Any], options: dict[str, Any], skip: set[str]
) -> None:
    known = _known_params(factory, skip)
    for key in options:
        if key not in known:
            raise ValueError(f"{key!r} is not an option of {kind}; known: {', '.join(known)}")


class FieldConfig(BaseModel):
    """The process: a registered field name and its options (e.g. wifi's SPEC 2 values)."""

    model_config = ConfigDict(extra="allow", frozen=True)
    name: str = "wifi"

    @model_validator(mode="after")
    def _options_known(self) -> FieldConfig:
        try:
            factory = FIELDS.entry(self.name).factory
        except UnknownNameError as err:
            raise ValueError(str(err)) from None
        _check_options(f"field {self.name!r}", factory, self.options, {"bounds", "self"})
        return self

    @property
    def options(self) -> dict[str, Any]:
        """Everything but ``name``, passed to the field's constructor."""
        return dict(self.model_extra or {})


class ModelConfig(Strict):
    """How the GP map learns (SPEC 3; see :class:`adaptsamp.models.FitSettings`)."""

    priors: bool = True
    refit_every: PositiveInt = 1
    cold_start_every: NonNegativeInt = 10
    cold_start_first: NonNegativeInt = 5
    jump_tolerance: PositiveFloat = 0.25
    max_iterations: PositiveInt = 200
    rival_margin: NonNegativeFloat = 0.25


class AcquisitionConfig(Strict):
    """Settings shared by the information functions (SPEC 4)."""

    scale: Literal["raw", "minmax"] = "raw"
    threshold: PositiveFloat = 5.0


class TeamConfig(Strict):
    """The robots of a scenario; each per-robot value is a scalar or one per robot."""

    starts: list[Point] = Field(min_length=1)
    speed: PositiveFloat | list[PositiveFloat]
    battery_s: PositiveFloat | list[PositiveFloat]
    sample_time_s: PositiveFloat | list[PositiveFloat]
    motion: str = "straight_line"
    cost: str = "time_budget"

    @model_validator(mode="after")
    def _lists_match(self) -> TeamConfig:
        n = len(self.starts)
        for key in ("speed", "battery_s", "sample_time_s"):
            value = getattr(self, key)
            if isinstance(value, list) and len(value) != n:
                raise ValueError(f"{key} has {len(value)} values for {n} robots")
        for i, p in enumerate(self.starts):
            for j in range(i):
                if tuple(self.starts[j]) == tuple(p):
                    raise ValueError(
                        f"robots {j} and {i} start at the same point {list(p)}: "
                        "their Voronoi partition is degenerate"
                    )
        for name, registry in (("motion", MOTION_MODELS), ("cost", COST_MODELS)):
            if getattr(self, name) not in registry:
                raise ValueError(
                    str(UnknownNameError(registry.kind, getattr(self, name), registry.names()))
                )
        return self

    def per_robot(self, key: str) -> list[float]:
        """The value of ``key`` for each robot."""
        value = getattr(self, key)
        return list(value) if isinstance(value, list) else [value] * len(self.starts)


class ScenarioConfig(BaseModel):
    """Overrides for one scenario: its team, field/model/acquisition, and its options
    (``rows``/``cols`` for HT, ``walk_samples``/``step`` for RW, FVP and DVP)."""

    model_config = ConfigDict(extra="allow", frozen=True)
    team: TeamConfig | None = None
    field: dict[str, Any] | None = None
    model: ModelConfig | None = None
    acquisition: AcquisitionConfig | None = None

    @property
    def options(self) -> dict[str, Any]:
        """The scenario's own options, passed to its factory."""
        return dict(self.model_extra or {})


class SweepConfig(Strict):
    """The study design: scenarios x variants x sources x trials (SPEC 8)."""

    scenarios: list[str] = Field(min_length=1)
    variants: list[str] = Field(default_factory=lambda: list(STUDY_VARIANTS), min_length=1)
    sources: list[Point] | None = Field(default=None, min_length=1)
    trials: PositiveInt = 1

    @field_validator("scenarios", "variants")
    @classmethod
    def _unique(cls, v: list[str]) -> list[str]:
        dup = sorted({n for n in v if v.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate names: {', '.join(dup)}")
        return v

    @field_validator("scenarios")
    @classmethod
    def _scenarios_known(cls, v: list[str]) -> list[str]:
        return [_known(SCENARIOS, n) for n in v]

    @field_validator("variants")
    @classmethod
    def _variants_known(cls, v: list[str]) -> list[str]:
        return [_known(VARIANTS, n) for n in v]


def _known(registry: Any, name: str) -> str:
    if name not in registry:
        raise ValueError(str(UnknownNameError(registry.kind, name, registry.names())))
    return name


class StudyConfig(Strict):
    """A whole study: what every run shares, and the sweep that expands into runs."""

    name: str = "study"
    seed: int = 0
    workspace: WorkspaceConfig = WorkspaceConfig()
    field: FieldConfig = FieldConfig()
    model: ModelConfig = ModelConfig()
    acquisition: AcquisitionConfig = AcquisitionConfig()
    scenarios: dict[str, ScenarioConfig] = Field(default_factory=dict)
    sweep: SweepConfig

    @model_validator(mode="after")
    def _consistent(self) -> StudyConfig:
        for name in self.scenarios:
            _known(SCENARIOS, name)
        for name, sc in self.scenarios.items():
            skip = {"bounds", "robots"}
            try:
                _check_options(
                    f"scenario {name!r}",
                    SCENARIOS.entry(name).factory,
                    sc.options,
                    skip,
                )
            except ValueError as err:
                raise ValueError(f"scenarios.{name}: {err}") from None
            if sc.team is not None:
                for i, p in enumerate(sc.team.starts):
                    if not self.workspace.contains(p):
                        raise ValueError(
                            f"scenarios.{name}.team.starts[{i}]: {list(p)} is outside the workspace"
                        )
        for i, p in enumerate(self.sweep.sources or []):
            if not self.workspace.contains(p):
                raise ValueError(f"sweep.sources[{i}]: {list(p)} is outside the workspace")
        source = self.field.options.get("source")
        if source is not None and not self.workspace.contains(tuple(source)):
            raise ValueError(f"field.source: {list(source)} is outside the workspace")
        return self
