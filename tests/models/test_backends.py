"""Map backends: the registry, the conformance case, fast vs botorch on the same data and runs."""

from __future__ import annotations

import unittest
from typing import Any

import numpy as np
import pytest
import torch
from pydantic import ValidationError

from adaptsamp.acquisition import MeanVariance
from adaptsamp.config.schema import ModelConfig
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.metrics import rmse
from adaptsamp.models import (
    MAP_BACKENDS,
    BoTorchLoopMap,
    FieldMap,
    GPMap,
    Hyperparameters,
    MapPrediction,
    ModelSettings,
    backend_factory,
)
from adaptsamp.models.kernels import Matern
from adaptsamp.registry import UnknownNameError
from adaptsamp.runs import model_setup
from adaptsamp.study import execute, expand, parse_study
from adaptsamp.testing import MapBackendTestCase
from adaptsamp.workspace import Workspace
from benchmarks.sklearn_map import SklearnLoopMap
from tests.conftest import small_study

D = torch.float64
WS = Workspace()
C = WS.candidates()


# Conformance -------------------------------------------------------------------
class TestFastBackend(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        return backend_factory("fast")(bounds=bounds, candidates=candidates, settings=settings)


class TestFastBackendSingleOptimum(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        factory = backend_factory("fast", rival_margin=0.0, cold_start_every=0)
        return factory(bounds=bounds, candidates=candidates, settings=settings)


class TestSparseBackend(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        factory = backend_factory("sparse", inducing=60)
        return factory(bounds=bounds, candidates=candidates, settings=settings)


class TestAutoBackendAfterItsSwitch(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        factory = backend_factory("auto", threshold=10, inducing=60)
        return factory(bounds=bounds, candidates=candidates, settings=settings)


class TestBoTorchBackend(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        return backend_factory("botorch")(bounds=bounds, candidates=candidates, settings=settings)


@pytest.mark.slow
class TestBoTorchBackendMatern(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        factory = backend_factory("botorch", kernel="matern52", mean="constant")
        return factory(bounds=bounds, candidates=candidates, settings=settings)


class TestScikitLearnLoop(MapBackendTestCase, unittest.TestCase):
    conditions_on_observations = False  # a reference map's model: posteriors only

    def create_map(self, bounds, candidates, settings):
        return SklearnLoopMap(bounds=bounds, candidates=candidates, settings=settings)


# Registry ----------------------------------------------------------------------
def test_registry_holds_the_backends():
    assert MAP_BACKENDS.names()[:4] == ["fast", "botorch", "sparse", "auto"]
    assert MAP_BACKENDS.entry("fast").factory is GPMap
    assert MAP_BACKENDS.entry("botorch").factory is BoTorchLoopMap
    with pytest.raises(UnknownNameError, match="did you mean 'botorch'"):
        backend_factory("botorc")


def test_options_are_declared_in_the_factory_signature():
    fast = MAP_BACKENDS.entry("fast")
    assert fast.defaults() == {
        "cold_start_every": 10,
        "cold_start_first": 5,
        "jump_tolerance": 0.25,
        "max_iterations": 200,
        "rival_margin": 0.25,
        "mean": "data",
        "units": "standardised",
        "hyperparameters": "learned",
        "start": "botorch",
    }
    assert MAP_BACKENDS.entry("botorch").defaults() == {
        "kernel": None,
        "mean": "data",
        "units": "standardised",
        "hyperparameters": "learned",
        "start": "botorch",
    }
    # bounds, candidates and settings are what the engine supplies, not options.
    assert "settings" not in fast.options.model_fields


def test_model_config_maps_onto_settings_and_the_backend():
    fields = ModelConfig.model_fields
    assert set(fields) == {
        "priors",
        "refit_every",
        "surprise_residual",
        "surprise_loss",
        "kernel",
        "backend",
    }
    config = ModelConfig(
        priors=False, refit_every=3, surprise_residual=4.0, backend={"rival_margin": 0.0}
    )
    settings, factory = model_setup(config)
    assert settings == ModelSettings(use_priors=False, refit_every=3, surprise_residual=4.0)
    m = factory(bounds=WS.bounds, candidates=C, settings=settings)
    assert isinstance(m, GPMap) and m.settings == settings
    assert m.fit_options.rival_margin == 0.0 and m.fit_options.use_priors is False
    assert m.cold_start_every == 10
    _, factory = model_setup(ModelConfig(backend="botorch"))
    assert isinstance(factory(bounds=WS.bounds, candidates=C, settings=settings), BoTorchLoopMap)


def test_a_backend_is_named_as_a_config_names_it():
    m = backend_factory({"name": "fast", "rival_margin": 0.0}, max_iterations=50)(
        bounds=WS.bounds, candidates=C, settings=ModelSettings()
    )
    assert m.fit_options.rival_margin == 0.0 and m.fit_options.max_iterations == 50
    component = MAP_BACKENDS.component({"name": "botorch", "kernel": "matern32"})
    m = backend_factory(component)(bounds=WS.bounds, candidates=C, settings=ModelSettings())
    assert isinstance(m, BoTorchLoopMap) and m.kernel == Matern(nu=1.5)


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"cold_starts": 3}, "cold_starts"),
        ({"kernel": "se"}, "kernel"),
        ({"jump_tolerance": float("nan")}, "jump_tolerance"),
        ({"rival_margin": -0.1}, "rival_margin"),
        ({"cold_start_every": 2.5}, "cold_start_every"),
        ({"max_iterations": "200"}, "max_iterations"),
    ],
)
def test_bad_fast_options_fail_at_their_key(options, key):
    with pytest.raises(ValidationError) as err:
        backend_factory("fast", **options)
    assert [e["loc"] for e in err.value.errors()] == [(key,)]


def test_bad_botorch_options_and_settings_fail_clearly():
    with pytest.raises(ValidationError, match="'data', 'constant', 'zero' or a mean function"):
        backend_factory("botorch", mean="learned")
    with pytest.raises(UnknownNameError, match="unknown kernel 'rbf'"):
        backend_factory("botorch", kernel="rbf")(bounds=WS.bounds, candidates=C)
    with pytest.raises(ValueError, match="refit_every must be >= 1"):
        ModelSettings(refit_every=0)
    with pytest.raises(TypeError, match="whole number"):
        ModelSettings(refit_every=2.0)


def test_refit_schedule():
    due = [n for n in range(12) if ModelSettings(refit_every=4).refit_due(n)]
    assert due == [1, 5, 9]
    assert [n for n in range(4) if ModelSettings().refit_due(n)] == [1, 2, 3]


def test_a_backend_from_outside_the_package_runs_a_study_run():
    class Frozen(FieldMap):
        """A plugin backend: the fast map that never re-learns after the first fit."""

        def __init__(self, bounds, candidates, settings=ModelSettings(), *, scale: float = 1.0):
            self.inner, self.scale = GPMap(bounds, candidates, settings), scale

        num_samples = property(lambda self: self.inner.num_samples)

        def add(self, x, y):
            self.inner.add(x, y)

        def refit(self):
            return self.inner.refit() if self.inner.num_samples == 1 else True

        def predict(self) -> MapPrediction:
            return self.inner.predict()

        def model(self):
            return self.inner.model()

        def hyperparameters(self) -> Hyperparameters:
            return self.inner.hyperparameters()

    MAP_BACKENDS.add("frozen-test", Frozen)
    try:
        assert MAP_BACKENDS.entry("frozen-test").defaults() == {"scale": 1.0}
        (spec,) = expand(parse_study(small_study(["RW"], ["Alpha0.5"], battery=30.0)))
        frame = execute(spec, backend_factory("frozen-test", scale=2.0))
        assert frame["lengthscale"].nunique() == 1 and len(frame) > 5
    finally:
        MAP_BACKENDS.remove("frozen-test")


# fast vs botorch ---------------------------------------------------------------
def fed(factory: Any, X: torch.Tensor, Y: torch.Tensor, hp: Hyperparameters | None = None):
    m = factory(bounds=WS.bounds, candidates=C, settings=ModelSettings())
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    if hp is None:
        assert m.refit()
    elif isinstance(m, GPMap):
        m.hp = hp
    else:
        m.set_hyperparameters(hp)
    return m


@pytest.mark.parametrize(
    ("seed", "n_distinct", "replicate"),
    [
        (0, 20, 5),
        (1, 40, 30),
        (2, 60, 0),
        pytest.param(3, 20, 5, marks=pytest.mark.slow),
        pytest.param(4, 40, 30, marks=pytest.mark.slow),
        pytest.param(5, 60, 0, marks=pytest.mark.slow),
    ],
)
def test_both_backends_give_the_same_map_on_the_same_data(seed, n_distinct, replicate):
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    X = C[torch.randint(0, len(C), (n_distinct,), generator=g)]
    X = torch.cat([X, X[:1].repeat(replicate, 1)])
    Y = field(X, generator=g)
    truth = field.evaluate_true(C)
    # At the same hyperparameters the maps are the same to rounding.
    hp = Hyperparameters(0.2, 1.5, 0.005)
    fast, ref = (fed(backend_factory(b), X, Y, hp).predict() for b in ("fast", "botorch"))
    assert abs(rmse(fast.mean, truth) - rmse(ref.mean, truth)) < 1e-6
    assert rmse(fast.mean, ref.mean) < 1e-6
    # Each fitted by its own optimiser: the same optimum of the same MAP
    # objective; both stop at a gradient tolerance, which leaves ~1e-5 dBm.
    fast_map, ref_map = (fed(backend_factory(b), X, Y) for b in ("fast", "botorch"))
    fast, ref = fast_map.predict(), ref_map.predict()
    assert abs(rmse(fast.mean, truth) - rmse(ref.mean, truth)) < 2e-5
    assert rmse(fast.mean, ref.mean) < 1e-4
    a, b = fast_map.hyperparameters(), ref_map.hyperparameters()
    assert a.lengthscale == pytest.approx(b.lengthscale, rel=1e-4)
    assert a.noise == pytest.approx(b.noise, rel=1e-3)


class Recorder(FieldMap):
    """Delegates to a map and keeps the BoTorch model of every adaptive request."""

    def __init__(self, inner: FieldMap, models: dict[int, Any]) -> None:
        self.inner, self.models = inner, models

    num_samples = property(lambda self: self.inner.num_samples)

    def add(self, x, y):
        self.inner.add(x, y)

    def refit(self):
        return self.inner.refit()

    def predict(self):
        return self.inner.predict()

    def hyperparameters(self):
        return self.inner.hyperparameters()

    def model(self):
        self.models[self.inner.num_samples] = self.inner.model()
        return self.models[self.inner.num_samples]


def recorded_run(spec, backend: str) -> tuple[Any, dict[int, Any]]:
    models: dict[int, Any] = {}
    inner = backend_factory(backend)

    def factory(**kwargs):
        return Recorder(inner(**kwargs), models)

    return execute(spec, factory), models


@pytest.mark.slow
@pytest.mark.parametrize(
    ("variant", "battery", "seed", "identical"),
    [("Alpha0.5", 80.0, 7, True), ("MaxVar", 80.0, 7, True), ("Alpha0.5", 150.0, 1, False)],
)
def test_both_backends_choose_the_same_targets_while_their_fits_agree(
    variant, battery, seed, identical
):
    """Same walk, same noise: the paths are the same until the maps' choices are a
    near-tie, or until the two optimisers reach different optima (two basins)."""
    cfg = small_study(["RW"], [variant], battery=battery, seed=seed)
    (spec,) = expand(parse_study(cfg))
    fast, fast_models = recorded_run(spec, "fast")
    ref, ref_models = recorded_run(spec, "botorch")
    xy_fast, xy_ref = fast[["x", "y"]].to_numpy(), ref[["x", "y"]].to_numpy()
    n = min(len(xy_fast), len(xy_ref))
    differs = (xy_fast[:n] != xy_ref[:n]).any(axis=1)
    assert bool(differs.any()) != identical
    k = int(differs.argmax()) if differs.any() else n  # rows 0..k-1 are shared
    walk = 5
    assert k > walk, "the adaptive phase should agree for a while"
    np.testing.assert_allclose(fast["rmse"][: k - 1], ref["rmse"][: k - 1], rtol=0, atol=1e-3)
    if identical:
        assert len(fast) == len(ref)
        return
    # Row k's target was chosen with k samples, from each map's own fit.
    same_fit = fast["lengthscale"][k - 1] == pytest.approx(ref["lengthscale"][k - 1], rel=1e-3)
    alpha = {"Alpha0.5": 0.5, "MaxVar": 0.0}[variant]
    targets = torch.tensor(np.stack([xy_fast[k], xy_ref[k]])).unsqueeze(-2)
    for models in (fast_models, ref_models):
        acqf = MeanVariance(models[k], alpha, 1.0 - alpha)
        with torch.no_grad():
            a, b = acqf(targets).tolist()
            values = acqf(C.unsqueeze(-2))
        near_tie = abs(a - b) < 1e-4 * float(values.max() - values.min())
        assert near_tie or not same_fit, (k, a, b)
