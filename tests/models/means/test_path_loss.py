"""The path-loss mean function: learned with the GP, its source estimate, its refusals."""

import math

import pandas as pd
import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from gpytorch.mlls import ExactMarginalLogLikelihood

from adaptsamp.cli import main
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import MAP_BACKENDS, BoTorchLoopMap, GPMap
from adaptsamp.models.map_choices import ChoiceError, MapChoices
from adaptsamp.models.means import MEANS, Frame, PathLoss, PathLossMean
from adaptsamp.study import execute, expand, parse_study
from tests.conftest import small_study

BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
QUICK = "configs/quick.yaml"


def noise_free(field, n: int = 40, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    X = torch.rand(n, 2, generator=g, dtype=torch.float64) * (BOUNDS[1] - BOUNDS[0])
    return X, field.evaluate_true(X).unsqueeze(-1)


@pytest.mark.parametrize("source,n,base", [((6.5, 3.0), 3.0, "e"), ((2.0, 11.0), 2.2, "10")])
def test_the_mean_recovers_source_exponent_and_reference_power_from_the_law(source, n, base):
    # Pure maximum likelihood: with the outputscale's hyperprior, a GP of long lengthscale
    # may hold part of P0 as a constant residual at an all but equal likelihood.
    field = WiFiPathLoss(BOUNDS, source=source, path_loss_exponent=n, log_base=base)
    X, Y = noise_free(field)
    mean_function = MEANS.component({"name": "path_loss", "log_base": base})
    gp = MapChoices(mean_function).botorch_model(X, Y, BOUNDS, use_priors=False)
    fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
    mean = gp.mean_module
    assert isinstance(mean, PathLossMean)
    truth = torch.tensor(source, dtype=torch.float64)
    torch.testing.assert_close(mean.source_estimate(), truth, atol=1e-3, rtol=0)
    assert float(mean.exponent.detach()) == pytest.approx(n, abs=1e-3)
    assert float(mean.reference_power.detach()) == pytest.approx(field.rss_d0, abs=1e-2)


def test_with_the_hyperpriors_the_source_and_exponent_are_still_recovered():
    field = WiFiPathLoss(BOUNDS, source=(6.5, 3.0), path_loss_exponent=3.0)
    X, Y = noise_free(field)
    map_ = BoTorchLoopMap(BOUNDS, X, mean="path_loss")
    for x, y in zip(X, Y, strict=True):
        map_.add(x, float(y))
    assert map_.refit()
    mean = map_.model().mean_module
    truth = torch.tensor([6.5, 3.0], dtype=torch.float64)
    torch.testing.assert_close(mean.source_estimate(), truth, atol=1e-2, rtol=0)
    assert float(mean.exponent.detach()) == pytest.approx(3.0, abs=1e-2)
    # The map itself (mean function and GP) is the field.
    torch.testing.assert_close(map_.predict().mean, field.evaluate_true(X), atol=0.05, rtol=0)


def test_the_module_is_the_fields_law_in_the_models_units():
    field = WiFiPathLoss(BOUNDS, source=(4.0, 7.0), path_loss_exponent=3.0, reference_distance=2.0)
    frame = Frame(torch.tensor([0.0, 0.0], dtype=torch.float64), 14.0, y_mean=-60.0, y_std=8.0)
    module = PathLossMean(
        frame, BOUNDS, torch.tensor([4.0, 7.0], dtype=torch.float64), field.rss_d0, 3.0, math.e, 2.0
    )
    X, _ = noise_free(field, 25)
    X = torch.cat([X, torch.tensor([[4.0, 7.0], [4.5, 7.5]], dtype=torch.float64)])
    with torch.no_grad():
        model_units = module(X / 14.0)
    torch.testing.assert_close(model_units * 8.0 - 60.0, field.evaluate_true(X), atol=1e-6, rtol=0)


def test_the_source_starts_at_the_strongest_measurement_inside_the_workspace():
    X = torch.tensor([[1.0, 1.0], [9.0, 14.0], [5.0, 5.0]], dtype=torch.float64)
    Y = torch.tensor([[-70.0], [-30.0], [-60.0]], dtype=torch.float64)
    frame = Frame(torch.zeros(2, dtype=torch.float64), 14.0)
    module = PathLoss().module(X, Y, BOUNDS, frame)
    start = module.source_estimate()
    assert torch.all(start <= BOUNDS[1]) and torch.all(start >= BOUNDS[0])
    torch.testing.assert_close(start, X[1], atol=1e-2, rtol=0)  # just inside the corner
    assert 0 < float(module.exponent.detach()) < 10


def test_the_start_is_the_same_bit_for_bit_wherever_the_data_lie_in_memory():
    # A LAPACK least squares (MKL's) rounds differently with the data's alignment; the
    # start of every fit, and so every fit, would then differ between runs of one seed.
    field = WiFiPathLoss(BOUNDS, source=(4.0, 7.0), path_loss_exponent=3.0)
    X, Y = noise_free(field, 7, seed=3)
    Y = Y + torch.linspace(-1.0, 1.0, 7, dtype=torch.float64).unsqueeze(-1)  # not the law
    frame = Frame(torch.zeros(2, dtype=torch.float64), 14.0, y_mean=-60.0, y_std=8.0)
    starts = set()
    for offset in range(9):  # the same values at nine storage offsets
        Xs = torch.zeros(offset + 7, 2, dtype=torch.float64)[offset:]
        Ys = torch.zeros(offset + 7, 1, dtype=torch.float64)[offset:]
        Xs.copy_(X)
        Ys.copy_(Y)
        module = PathLoss().module(Xs, Ys, BOUNDS, frame)
        starts.add(tuple(float(v) for v in module.state_dict()["raw_exponent"].reshape(-1)))
        starts.add(tuple(float(v) for v in module.state_dict()["raw_power"].reshape(-1)))
    assert len(starts) == 2  # one exponent, one reference power


def test_a_path_loss_run_repeated_in_one_process_is_the_same_bit_for_bit():
    cfg = small_study(["RW"], ["MaxVar"], battery=25.0)
    cfg["model"] = {"backend": {"name": "botorch", "mean": "path_loss"}}
    spec = expand(parse_study(cfg))[0]
    first, second = execute(spec), execute(spec)
    assert len(first) > 5
    pd.testing.assert_frame_equal(first, second, check_exact=True)


def test_the_botorch_map_reports_its_source_estimate_and_others_none():
    field = WiFiPathLoss(BOUNDS, source=(6.0, 4.0))
    X, Y = noise_free(field, 12)
    maps = [BoTorchLoopMap(BOUNDS, X, mean="path_loss"), BoTorchLoopMap(BOUNDS, X)]
    for m in maps:
        assert m.source_estimate() is None  # nothing measured yet
        for x, y in zip(X, Y, strict=True):
            m.add(x, float(y))
        assert m.refit()
    estimate = maps[0].source_estimate()
    # Twelve samples, the hyperpriors on: near the source, inside the workspace.
    assert estimate is not None and float((estimate - torch.tensor([6.0, 4.0])).norm()) < 1.0
    assert maps[1].source_estimate() is None
    # Off-schedule (a new sample, no refit) the fitted mean is kept on the new data.
    x = torch.tensor([1.0, 1.0], dtype=torch.float64)
    maps[0].add(x, float(field.evaluate_true(x)))
    torch.testing.assert_close(maps[0].source_estimate(), estimate)


def test_a_run_table_has_the_estimate_beside_localized_only_with_a_source_estimate():
    cfg = small_study(["RW"], ["MaxVar"], battery=25.0)
    plain = execute(expand(parse_study(cfg))[0])
    assert not any(c.startswith("source_estimate") for c in plain.columns)
    cfg["model"] = {"backend": {"name": "botorch", "mean": "path_loss"}}
    frame = execute(expand(parse_study(cfg))[0])
    at = list(frame.columns).index("localized")
    assert list(frame.columns)[at + 1 : at + 3] == ["source_estimate_x", "source_estimate_y"]
    assert frame[["source_estimate_x", "source_estimate_y"]].notna().all().all()
    inside = frame["source_estimate_x"].between(0, 9) & frame["source_estimate_y"].between(0, 14)
    assert inside.all()


def test_the_fast_backend_refuses_a_mean_function_naming_the_botorch_backend():
    with pytest.raises(ChoiceError) as err:
        GPMap(BOUNDS, BOUNDS, mean="path_loss")
    assert err.value.option == "mean"
    assert "botorch backend" in str(err.value)


def test_the_mean_option_keeps_the_prior_means_as_names():
    options = MAP_BACKENDS.entry("botorch").validate({"mean": "constant"})
    assert options["mean"] == "constant"
    options = MAP_BACKENDS.entry("botorch").validate(
        {"mean": {"name": "path_loss", "log_base": 10}}
    )
    assert options["mean"].name == "path_loss" and options["mean"].options["log_base"] == "10"


@pytest.mark.parametrize(
    "override,expected",
    [
        (
            "model.backend.mean=median",
            "model.backend.mean: must be 'data', 'constant', 'zero' or a mean function "
            "('path_loss'), got 'median'",
        ),
        (
            "model.backend.mean=path_loss",
            "model.backend.mean: the mean function 'path_loss' is learned by the botorch backend",
        ),
        (
            "model.backend={name: botorch, mean: {name: path_loss, reference_distance: .nan}}",
            "model.backend.mean.reference_distance: must be a finite number, got .nan",
        ),
        (
            "model.backend={name: botorch, mean: {name: path_loss, log_base: 2}}",
            "model.backend.mean.log_base: must be 'e' or '10', got 2",
        ),
        (
            "model.backend={name: botorch, mean: {name: path_loss, source: [1, 2]}}",
            "model.backend.mean.source: unknown key",
        ),
    ],
)
def test_a_bad_mean_exits_2_naming_its_key(override, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", QUICK, "--set", override, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()
