"""The guarded warm fits of a run against a cold start at every sample.

A multi-robot run's loss surface has two basins (a short and a long lengthscale)
whose order changes as samples arrive; a lone warm start stays in its basin.
These tests replay the samples of such a run and compare the map's fit after
every sample with an L-BFGS-B fit from the cold-start values.
"""

from __future__ import annotations

import pytest
import torch
from threadpoolctl import threadpool_limits

from adaptsamp.models import GPMap, Hyperparameters
from adaptsamp.models.exact.fitting import fit_from, fit_hyperparameters
from adaptsamp.study import build, execute, expand, parse_study

SAME_OPTIMUM = 1e-4


@pytest.fixture(scope="module")
def fvp_run():
    # FVP with Alpha0.25, source (4, 7), 4th trial: of the 15 multi-robot runs
    # scanned (DVP/FVP x Alpha0.25, DVP x MaxVar; 5 trials each) the one where
    # a lone warm start is stuck longest (26 of 263 fits; 0 with rivals).
    cfg = {
        "name": "fits",
        "seed": 2026,
        "field": {"name": "wifi", "path_loss_exponent": 3, "log_base": "e"},
        "sweep": {
            "scenarios": ["FVP"],
            "variants": ["Alpha0.25"],
            "sources": [[4.0, 7.0]],
            "trials": 4,
        },
    }
    spec = expand(parse_study(cfg))[3]
    return spec, execute(spec)


def replay(spec, frame, **options) -> list[float]:
    """Per sample: the map's loss minus a cold L-BFGS-B fit's (positive: the map is stuck)."""
    with threadpool_limits(1):  # as in a run: one BLAS thread
        return _replay(spec, frame, **options)


def _replay(spec, frame, **options) -> list[float]:
    sim = build(spec)
    m = GPMap(sim.setup.workspace.bounds, sim.candidates, sim.setup.model, **options)
    gaps = []
    xy = torch.tensor(frame[["x", "y"]].to_numpy())
    for x, value in zip(xy, frame["value"], strict=True):
        m.add(x, float(value))
        assert m.refit()
        cold = fit_from(Hyperparameters.initial(), m.standardized(), m.fit_options)
        gaps.append(m._fit.loss - cold.loss)
    return gaps


def test_replay_reproduces_the_run(fvp_run):
    spec, frame = fvp_run
    sim = build(spec)
    m = GPMap(sim.setup.workspace.bounds, sim.candidates, sim.setup.model)
    xy = torch.tensor(frame[["x", "y"]].to_numpy())
    with threadpool_limits(1):
        for x, value in zip(xy, frame["value"], strict=True):
            m.add(x, float(value))
            m.refit()
    assert m.hyperparameters().lengthscale == frame["lengthscale"].iloc[-1]


def test_warm_fits_with_rivals_rarely_trail_a_cold_start(fvp_run):
    spec, frame = fvp_run
    gaps = replay(spec, frame)
    stuck = sum(g > SAME_OPTIMUM for g in gaps)
    assert stuck <= 0.01 * len(gaps), stuck
    # The other way round is fine: the map often holds a better optimum than
    # the cold start reaches.
    assert min(gaps) < -SAME_OPTIMUM


def test_a_lone_warm_start_sticks_in_its_basin(fvp_run):
    # The mechanism the rivals fix: without them, and with rare cold starts,
    # the same samples leave the map in the worse basin for long stretches.
    spec, frame = fvp_run
    stuck = sum(
        g > SAME_OPTIMUM for g in replay(spec, frame, rival_margin=0.0, cold_start_every=25)
    )
    assert stuck >= 0.05 * len(frame), stuck


def test_the_better_rival_takes_over(fvp_run):
    spec, frame = fvp_run
    sim = build(spec)
    m = GPMap(sim.setup.workspace.bounds, sim.candidates, sim.setup.model)
    xy = torch.tensor(frame[["x", "y"]].to_numpy())
    for x, value in zip(xy[:120], frame["value"][:120], strict=True):
        m.add(x, float(value))
    data, settings = m.standardized(), m.fit_options
    short = fit_from(Hyperparameters(0.1, 1.0, 1e-3), data, settings)
    long = fit_from(Hyperparameters(0.3, 1.0, 1e-2), data, settings)
    assert abs(short.hp.lengthscale - long.hp.lengthscale) > 0.05  # two basins
    worse, better = sorted([short, long], key=lambda r: r.loss, reverse=True)
    previous = type(worse)(worse.hp, worse.loss, True, 0, worse.curvature, better)
    result = fit_hyperparameters(previous, data, settings, cold_start=False)
    assert result.loss == pytest.approx(better.loss, abs=1e-8)
    assert result.rival is not None
    assert result.rival.loss == pytest.approx(worse.loss, abs=1e-8)
