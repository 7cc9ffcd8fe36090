"""Extending adaptsamp from outside the package: one new component of every kind,
registered here (no file under adaptsamp/ changes), used from a YAML config with
options, and documented by ``adaptsamp schema``; and the registry's own rules."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any, Literal

import pandas as pd
import pytest
import shapely
import torch
from botorch.acquisition import AcquisitionFunction
from botorch.utils.transforms import t_batch_mode_transform
from torch import Tensor

from adaptsamp.acquisition import VARIANTS, Decision, Variant
from adaptsamp.cli import main
from adaptsamp.fields import FIELDS, Field
from adaptsamp.models import MAP_BACKENDS, GPMap
from adaptsamp.options import Finite, NonNegative, Point, Positive, PositiveInt
from adaptsamp.partition import PARTITIONS, Partition
from adaptsamp.registry import Component, Registry, UnknownNameError
from adaptsamp.robots import COST_MODELS, MOTION_MODELS, CostModel, Leg, MotionModel
from adaptsamp.scenarios import OPENINGS, Opening, Request

D = torch.float64


# One new component of each kind -------------------------------------------------
class TiltedCone(Field):
    """A cone peaking at ``peak``: value ``-slope * |q - peak|``.

    Args:
        slope: Fall per metre.
        peak: Where the cone peaks (the source to localise).
        noise_variance: Measurement noise variance.
    """

    def __init__(
        self, bounds: Tensor, slope: Positive = 1.0, peak: Point = (9.0, 14.0),
        noise_variance: Positive = 0.01,
    ) -> None:  # fmt: skip
        super().__init__(bounds, noise_variance)
        self.slope, self.peak = slope, torch.tensor(peak, dtype=D)

    def evaluate_true(self, X: Tensor) -> Tensor:
        return -self.slope * (X - self.peak).norm(dim=-1)

    @property
    def sources(self) -> Tensor:
        return self.peak.unsqueeze(0)


class Closeness(AcquisitionFunction):
    """``-|x - target|``: prefers the candidate nearest a fixed point."""

    def __init__(self, model: Any, target: Tensor) -> None:
        super().__init__(model)
        self.target = target

    @t_batch_mode_transform(expected_q=1)
    def forward(self, X: Tensor) -> Tensor:
        return -(X[..., 0, :] - self.target).norm(dim=-1)


class Toward(Variant):
    """Always heads for the candidate nearest ``target``.

    Args:
        target: The point to head for.
    """

    def __init__(self, target: Point = (0.0, 0.0)) -> None:
        self.target = torch.tensor(target, dtype=D)

    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        return Closeness(decision.model, self.target)


class Manhattan(MotionModel):
    """Along x, then along y, at constant speed, with a pause at the corner.

    Args:
        speed: Metres per second.
        turn_s: Seconds lost turning at the corner of an L-shaped leg.
    """

    def __init__(self, speed: Positive, turn_s: NonNegative = 0.0) -> None:
        self.speed, self.turn_s = speed, turn_s

    def leg(self, start: Tensor, end: Tensor) -> Leg:
        dx, dy = (end - start).abs().tolist()
        turn = self.turn_s if dx > 0 and dy > 0 else 0.0
        return Leg(start, end, dx + dy, (dx + dy) / self.speed + turn)

    def position(self, leg: Leg, elapsed: float) -> Tensor:
        if elapsed >= leg.duration:
            return leg.end
        along = max(elapsed, 0.0) * self.speed
        corner = torch.stack([leg.end[0], leg.start[1]])
        first = float((corner - leg.start).abs().sum())
        if along <= first:
            return leg.start + (corner - leg.start) * (along / first if first else 0.0)
        return corner + (leg.end - corner) * min((along - first) / (leg.length - first), 1.0)


class SampleQuota(CostModel):
    """A budget of measurements: each leg and measurement costs one.

    Args:
        samples: How many measurements the robot may take.
    """

    unit = "samples"

    def __init__(self, samples: PositiveInt = 10) -> None:
        self.samples = samples

    @property
    def budget(self) -> float:
        return float(self.samples)

    def cost(self, leg: Leg, sample_time_s: float) -> float:
        return 1.0


class Strips(Partition):
    """Robot ``i`` of ``r`` owns the ``i``-th of ``r`` equal strips of the workspace.

    Args:
        axis: Strips across ``x`` (vertical strips) or ``y``.
    """

    def __init__(self, bounds: Tensor, team: Any, axis: Literal["x", "y"] = "x") -> None:
        super().__init__(bounds)
        self.axis, self.count = (0 if axis == "x" else 1), len(team)

    def _width(self) -> float:
        return float(self.bounds[1, self.axis] - self.bounds[0, self.axis]) / self.count

    def sites(self, positions: Tensor) -> Tensor:
        return positions

    def labels(self, positions: Tensor, points: Tensor) -> Tensor:
        offset = points[:, self.axis] - self.bounds[0, self.axis]
        return (offset / self._width()).floor().long().clamp(0, self.count - 1)

    def cells(self, positions: Tensor) -> list[shapely.Polygon]:
        (x0, y0), (x1, y1) = self.bounds.tolist()
        w = self._width()
        if self.axis == 0:
            return [shapely.box(x0 + i * w, y0, x0 + (i + 1) * w, y1) for i in range(self.count)]
        return [shapely.box(x0, y0 + i * w, x1, y0 + (i + 1) * w) for i in range(self.count)]


class Corners(Opening):
    """Visits the workspace's corners in order, then hands over."""

    def __init__(self, corners: Tensor) -> None:
        self.corners, self.next = corners, 0

    def next_target(self, request: Request) -> Tensor | None:
        if self.next >= len(self.corners):
            return None
        self.next += 1
        return self.corners[self.next - 1]


def corners(bounds: Tensor, start: Tensor, baseline: bool, count: PositiveInt = 4) -> Corners:
    """The first ``count`` corners: (lo, lo), (hi, lo), (hi, hi), (lo, hi).

    Args:
        count: How many corners to visit (1 to 4).
    """
    (x0, y0), (x1, y1) = bounds.tolist()
    points = torch.tensor([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=D)
    return Corners(points[: min(count, 4)])


#: (tag, samples) of every refit a :class:`TaggedMap` made, to see it ran.
REFITS: list[tuple[str, int]] = []


class TaggedMap(GPMap):
    """The fast map, noting each refit under a tag.

    Args:
        tag: What the refits are noted under.
    """

    def __init__(self, bounds: Tensor, candidates: Tensor, settings: Any, tag: str = "x") -> None:
        super().__init__(bounds, candidates, settings)
        self.tag = tag

    def refit(self) -> bool:
        REFITS.append((self.tag, self.num_samples))
        return super().refit()


NEW: list[tuple[Registry[Any], str, Any]] = [
    (FIELDS, "test_cone", TiltedCone),
    (VARIANTS, "test_toward", Toward),
    (MOTION_MODELS, "test_manhattan", Manhattan),
    (COST_MODELS, "test_quota", SampleQuota),
    (PARTITIONS, "test_strips", Strips),
    (OPENINGS, "test_corners", corners),
    (MAP_BACKENDS, "test_tagged", TaggedMap),
]


@pytest.fixture
def registered() -> Iterator[None]:
    for registry, name, factory in NEW:
        registry.add(name, factory)
    yield
    for registry, name, _ in NEW:
        registry.remove(name)


def run(cfg: dict[str, Any], tmp_path: Any, write_config: Any) -> pd.DataFrame:
    """Run ``cfg`` from its YAML file in this process (the components live here)."""
    out = tmp_path / "out"
    path = write_config(cfg)
    assert main(["run", str(path), "--out", str(out), "--executor", "serial", "--quiet"]) == 0
    return pd.concat([pd.read_parquet(f) for f in sorted((out / "runs").glob("*.parquet"))])


def study(scenario: str, variants: list[Any], **extra: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "name": "ext",
        "seed": 1,
        "sweep": {"scenarios": [scenario], "variants": variants, "sources": [[4, 7]]},
        "scenarios": {scenario: {"team": {"battery_s": 60.0}}},
    }
    cfg.update(extra)
    return cfg


# Each kind from YAML ----------------------------------------------------------------
def test_a_new_field_with_options(registered, tmp_path, write_config):
    cfg = study("RW", ["MaxVar"], field={"name": "test_cone", "slope": 2.0, "peak": [8, 12]})
    cfg["sweep"].pop("sources")
    cfg["scenarios"]["RW"]["team"]["battery_s"] = 200.0
    df = run(cfg, tmp_path, write_config)
    truth = -2.0 * ((df["x"] - 8) ** 2 + (df["y"] - 12) ** 2) ** 0.5
    assert (df["value"] - truth).abs().max() < 0.6  # noise std 0.1
    assert df["localized"].iloc[-1] and df["rmse"].iloc[-1] < 1.0  # the map found the peak


def test_a_new_variant_with_options(registered, tmp_path, write_config):
    df = run(study("RW", [{"name": "test_toward", "target": [9, 14]}]), tmp_path, write_config)
    assert df["variant"].iloc[0] == "test_toward(target=[9, 14])"
    adaptive = df[df["phase"] == "adaptive"]
    assert len(adaptive) > 0 and (adaptive["x"] == 9).all() and (adaptive["y"] == 14).all()


def test_a_new_motion_model_with_options(registered, tmp_path, write_config):
    team = {"motion": "test_manhattan", "speed": 2.0, "turn_s": 0.5, "battery_s": 60.0}
    cfg = study("RW", ["MaxVar"], scenarios={"RW": {"team": team}})
    df = run(cfg, tmp_path, write_config)
    x, y = [4.5, *df["x"]], [0.0, *df["y"]]
    dx = [abs(b - a) for a, b in zip(x[:-1], x[1:], strict=True)]
    dy = [abs(b - a) for a, b in zip(y[:-1], y[1:], strict=True)]
    length = [a + b for a, b in zip(dx, dy, strict=True)]
    assert df["robot_distance"].tolist() == pytest.approx(pd.Series(length).cumsum().tolist())
    # The clock: L1 length / speed, a turn on L-shaped legs, the UAV's 2.15 s per sample.
    steps = [
        n / 2.0 + (0.5 if a > 0 and b > 0 else 0.0) + 2.15
        for n, a, b in zip(length, dx, dy, strict=True)
    ]
    assert df["time_s"].tolist() == pytest.approx(pd.Series(steps).cumsum().tolist())


def test_a_new_cost_model_with_options(registered, tmp_path, write_config):
    team = {"cost": {"name": "test_quota", "samples": 7}}
    df = run(study("RW", ["MaxVar"], scenarios={"RW": {"team": team}}), tmp_path, write_config)
    assert len(df) == 7 and df["robot_budget_used"].tolist() == [1, 2, 3, 4, 5, 6, 7]


def test_a_new_partition_with_options(registered, tmp_path, write_config):
    cfg = study(
        "FVP",
        ["MaxVar"],
        scenarios={
            "FVP": {"team": {"battery_s": 60.0}, "partition": {"name": "test_strips", "axis": "y"}}
        },
    )
    df = run(cfg, tmp_path, write_config)
    adaptive = df[df["phase"] == "adaptive"]
    strip = (adaptive["y"] / (14 / 3)).astype(int).clip(upper=2)
    assert len(adaptive) > 0 and (strip == adaptive["robot"]).all()


def test_a_new_opening_with_options(registered, tmp_path, write_config):
    cfg = study(
        "RW", ["baseline"], scenarios={"RW": {"opening": {"name": "test_corners", "count": 3}}}
    )
    df = run(cfg, tmp_path, write_config)
    assert df[["x", "y"]].values.tolist() == [[0, 0], [9, 0], [9, 14]]


def test_a_new_map_backend_with_options(registered, tmp_path, write_config):
    REFITS.clear()
    cfg = study(
        "RW",
        ["MaxVar"],
        model={"refit_every": 2, "backend": {"name": "test_tagged", "tag": "yaml"}},
    )
    df = run(cfg, tmp_path, write_config)
    assert REFITS and {t for t, _ in REFITS} == {"yaml"} and len(REFITS) == len(df)
    # The one refit schedule still decides: refits at samples 1, 3, 5, ...
    assert df["lengthscale"].iloc[1] == df["lengthscale"].iloc[0]


def test_schema_documents_every_new_component_and_its_options(registered, capsys):
    assert main(["schema"]) == 0
    text = capsys.readouterr().out
    schema = json.loads(text)
    for _, name, _ in NEW:
        assert f'"const": "{name}"' in text, name
    for option, described in [
        ("slope", "Fall per metre."),
        ("target", "The point to head for."),
        ("turn_s", "Seconds lost turning"),
        ("samples", "How many measurements"),
        ("axis", "Strips across"),
        ("count", "How many corners"),
        ("tag", "What the refits are noted under."),
    ]:
        assert f'"{option}"' in text and described in text, option
    assert "sweep" in schema["properties"]


# Bad options of new components are named like the built-ins' ------------------------
@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"field": {"name": "test_cone", "slope": -1}}, "field.slope"),
        ({"field": {"name": "test_cone", "slope": float("nan")}}, "field.slope"),
        (
            {"sweep": {"scenarios": ["RW"], "variants": [{"name": "test_toward", "target": [1]}]}},
            "sweep.variants[0].target[1]",
        ),
        ({"scenarios": {"RW": {"team": {"motion": "test_manhattan"}}}}, "scenarios.RW.team.speed"),
        ({"scenarios": {"RW": {"opening": {"name": "test_corners", "count": 0}}}}, "opening.count"),
        ({"scenarios": {"FVP": {"partition": {"name": "test_strips", "axis": "z"}}}}, "axis"),
    ],
)
def test_bad_options_of_new_components_exit_2(
    registered, change, message, tmp_path, write_config, capsys
):
    cfg = study("RW", ["MaxMean"])
    cfg.update(change)
    out = tmp_path / "out"
    assert main(["run", str(write_config(cfg)), "--out", str(out), "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
    assert not out.exists()


# The registry's rules ---------------------------------------------------------------
def test_options_come_from_the_signature_and_registered_defaults():
    registry: Registry[Any] = Registry("thing", context=("bounds",))

    def make(bounds: Tensor, size: Positive, level: Finite = 2.0, *, tag: str = "a") -> Any:
        return (size, level, tag)

    registry.add("t", make)
    registry.add("t3", make, level=3.0)
    assert set(registry.entry("t").options.model_fields) == {"size", "level", "tag"}
    assert registry.build({"name": "t3", "size": 1}, bounds=None) == (1.0, 3.0, "a")
    assert registry.component({"name": "t3", "size": 1, "level": 3.0}).options == {"size": 1.0}
    assert registry.component({"name": "t", "size": 2, "label": "x"}).title == "x"
    with pytest.raises(TypeError, match="unknown options"):
        registry.add("bad", make, colour=1)
    with pytest.raises(ValueError, match="already registered"):
        registry.add("t", make)


def test_titles_name_the_non_default_options():
    assert Component("UCB", {"beta": 4.0}).title == "UCB(beta=4)"
    assert (
        Component("weighted", {"beta": 0.9, "alpha": 0.1}).title == "weighted(alpha=0.1, beta=0.9)"
    )
    assert Component("MaxVar").title == "MaxVar"
    assert Component("MaxVar").to_config() == "MaxVar"
    assert Component("UCB", {"beta": 4.0}, "U").to_config() == {
        "name": "UCB",
        "beta": 4.0,
        "label": "U",
    }


def test_unknown_names_list_the_known_ones_and_the_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'MaxVar'"):
        VARIANTS.entry("MaxVr")


def test_a_class_of_the_wrong_kind_is_refused():
    with pytest.raises(ValueError, match="is not a Field"):
        FIELDS.add("not_a_field", Toward)
