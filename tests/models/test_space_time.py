"""The map over space and time: the static map at a very long timescale, the model at the
latest time, a moving source mapped as it is now, and bad timescales refused at their key."""

from __future__ import annotations

import math
import unittest

import pytest
import torch
from botorch.acquisition import PosteriorMean, qNegIntegratedPosteriorVariance
from botorch.optim import optimize_acqf_discrete
from pydantic import ValidationError

from adaptsamp.acquisition import VARIANTS
from adaptsamp.engine import TeamSession
from adaptsamp.fields import MovingWiFi
from adaptsamp.located import LocatedError
from adaptsamp.models import (
    MAP_BACKENDS,
    BoTorchLoopMap,
    SpaceTimeMap,
    backend_factory,
)
from adaptsamp.registry import Component
from adaptsamp.runs import assemble
from adaptsamp.study import ConfigError, execute, expand, parse_study
from adaptsamp.testing import MapBackendTestCase
from adaptsamp.workspace import Workspace
from tests.conftest import small_study

WS = Workspace()
C = WS.candidates()
D = torch.float64


class TestSpaceTimeBackend(MapBackendTestCase, unittest.TestCase):
    def create_map(self, bounds, candidates, settings):
        factory = backend_factory("spatiotemporal")
        return factory(bounds=bounds, candidates=candidates, settings=settings)


def samples(n: int = 40, seed: int = 0, velocity=(0.0, 0.0), every_s: float = 10.0):
    """``n`` measurements of a (moving) access point at random candidates, ``every_s`` apart."""
    g = torch.Generator().manual_seed(seed)
    X = C[torch.randperm(len(C), generator=g)[:n]]
    field = MovingWiFi(WS.bounds, (2.0, 2.0), velocity=velocity, duration_s=n * every_s)
    times = [every_s * i for i in range(n)]
    Y = [float(field.at(t)(x, generator=g)) for x, t in zip(X, times, strict=True)]
    return X, Y, times, field


def test_registered_with_its_options():
    entry = MAP_BACKENDS.entry("spatiotemporal")
    assert entry.factory is SpaceTimeMap
    assert entry.defaults() == {
        "temporal": Component("se"),
        "timescale": 300.0,
        "learn_timescale": True,
    }


@pytest.mark.slow
@pytest.mark.parametrize("hyperparameters", ["fixed", "learned"])
def test_a_very_long_timescale_is_the_static_map(hyperparameters):
    X, Y, times, _ = samples(30)
    space_time = SpaceTimeMap(WS.bounds, C, timescale=1e9, learn_timescale=False)
    static = BoTorchLoopMap(WS.bounds, C)
    for x, y, t in zip(X, Y, times, strict=True):
        space_time.add_at(x, y, t)
        static.add(x, y)
        if hyperparameters == "learned":
            assert space_time.refit() and static.refit()
    a, b = space_time.predict(), static.predict()
    torch.testing.assert_close(a.mean, b.mean, rtol=1e-9, atol=1e-9)
    torch.testing.assert_close(a.variance, b.variance, rtol=1e-8, atol=1e-10)
    hp_a, hp_b = space_time.hyperparameters(), static.hyperparameters()
    for name in ("lengthscale", "outputscale", "noise"):
        assert getattr(hp_a, name) == pytest.approx(getattr(hp_b, name), rel=1e-9)
    assert space_time.timescale == 1e9


def test_the_model_answers_at_the_latest_time_and_runs_botorch():
    X, Y, times, _ = samples(20, velocity=(0.02, 0.04))
    m = SpaceTimeMap(WS.bounds, C, timescale=60.0)
    for x, y, t in zip(X, Y, times, strict=True):
        m.add_at(x, y, t)
    assert m.refit()
    model, pred = m.model(), m.predict()
    now = torch.full((len(C), 1), times[-1], dtype=D)
    with torch.no_grad():
        at_now = model.posterior(torch.cat([C, now], dim=-1).unsqueeze(-2))
        earlier = model.posterior(torch.cat([C, now * 0], dim=-1).unsqueeze(-2))
    torch.testing.assert_close(at_now.mean.reshape(-1), pred.mean)
    torch.testing.assert_close(at_now.variance.reshape(-1), pred.variance)
    assert not torch.allclose(earlier.mean.reshape(-1), pred.mean, atol=1e-3)
    best, _ = optimize_acqf_discrete(PosteriorMean(model), q=1, choices=C)
    assert torch.equal(best[0], C[int(pred.mean.argmax())])
    # An acquisition that fantasises measurements (points of space: taken now).
    ipv = qNegIntegratedPosteriorVariance(model, mc_points=C[::7])
    with torch.no_grad():
        values = ipv(C[:5].unsqueeze(-2))
    assert values.shape == (5,) and bool(torch.isfinite(values).all())


def test_a_measurement_without_a_time_is_taken_at_the_latest():
    m = SpaceTimeMap(WS.bounds, C)
    m.add_at(C[0], -40.0, 12.0)
    m.add(C[1], -42.0)
    m.add_at(C[2], -41.0, 5.0)  # told late: the map still predicts at 12 s
    assert m.times == [12.0, 12.0, 5.0] and m.now == 12.0


def test_a_moving_source_is_mapped_as_it_is_now():
    X, Y, times, field = samples(60, seed=1, velocity=(0.01, 0.02), every_s=8.0)
    truth = field.at(times[-1]).evaluate_true(C)
    errors = {}
    for name, m in {
        "static": BoTorchLoopMap(WS.bounds, C),
        "space_time": SpaceTimeMap(WS.bounds, C),
    }.items():
        for x, y, t in zip(X, Y, times, strict=True):
            m.add_at(x, y, t)
        assert m.refit()
        errors[name] = float((m.predict().mean - truth).pow(2).mean().sqrt())
    assert errors["space_time"] < 0.7 * errors["static"], errors
    learned = SpaceTimeMap(WS.bounds, C)
    for x, y, t in zip(X, Y, times, strict=True):
        learned.add_at(x, y, t)
    learned.refit()
    assert 0 < learned.timescale < 1e4


@pytest.mark.parametrize("bad", [-1.0, 0.0, math.nan, math.inf, 2e9])
def test_a_bad_timescale_is_refused_at_its_key(bad):
    with pytest.raises(LocatedError) as err:
        SpaceTimeMap(WS.bounds, C, timescale=bad)
    assert err.value.path == ("timescale",)
    with pytest.raises(ValidationError) as invalid:
        backend_factory("spatiotemporal", timescale=bad)
    assert invalid.value.errors()[0]["loc"] == ("timescale",)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (-1.0, "model.backend.timescale: must be > 0, got -1.0"),
        (math.nan, "model.backend.timescale: must be a finite number, got .nan"),
    ],
)
def test_a_config_with_a_bad_timescale_is_refused_naming_the_key(bad, message):
    cfg = small_study(["RW"], ["MaxVar"])
    cfg["model"] = {"backend": {"name": "spatiotemporal", "timescale": bad}}
    with pytest.raises(ConfigError) as err:
        parse_study(cfg)
    assert err.value.messages == [message]


def test_a_bad_time_is_refused_and_nothing_kept():
    m = SpaceTimeMap(WS.bounds, C)
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="time"):
            m.add_at(C[0], -40.0, bad)
    assert m.num_samples == 0 and m.times == []


def test_the_session_stamps_each_measurement_with_its_time():
    cfg = small_study(["RW"], ["MaxVar"], battery=30.0)
    cfg["model"] = {"backend": {"name": "spatiotemporal"}}
    (spec,) = expand(parse_study(cfg))
    parts = assemble(spec)
    session = TeamSession(
        parts.workspace, parts.scenario, VARIANTS.build("MaxVar"), parts.map_factory, parts.settings
    )
    session.tell(0, 4.0, 3.0, -40.0, time=7.5)
    session.tell(0, 4.0, 5.0, -38.0, time=11.0)
    assert isinstance(session.field_map, SpaceTimeMap)
    assert session.field_map.times == [7.5, 11.0]


def test_a_run_with_the_map_over_time_on_a_static_field():
    cfg = small_study(["RW"], ["MaxVar"], battery=30.0)
    cfg["model"] = {"backend": {"name": "spatiotemporal", "temporal": "matern12"}}
    (spec,) = expand(parse_study(cfg))
    frame = execute(spec)
    assert len(frame) > 5 and frame["rmse"].notna().all() and frame["fit_ok"].all()
    assert execute(spec).equals(frame)  # a seed fixes it
