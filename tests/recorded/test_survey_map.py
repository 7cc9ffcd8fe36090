"""The map of a survey: every measurement into the map a model: section describes."""

from __future__ import annotations

import pytest
import torch

from adaptsamp.config.errors import ConfigError
from adaptsamp.config.schema import ModelConfig
from adaptsamp.engine.threads import one_thread
from adaptsamp.models import AutoMap, GPMap, SparseGPMap
from adaptsamp.recorded import map_survey, read_recording, survey
from adaptsamp.recorded.survey_map import recorded_model
from adaptsamp.runs import map_for
from tests.recorded.recordings import wifi_walk


@pytest.fixture
def walk_survey(tmp_path, walk):
    path = tmp_path / "walk.csv"
    walk.frame().to_csv(path, index=False)
    return survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0))


def test_the_map_is_the_exact_map_fed_every_measurement(walk_survey, walk):
    result = map_survey(walk_survey)
    ws = walk_survey.workspace
    with one_thread():  # as the map is computed, so the bits agree
        direct = GPMap(ws.bounds, ws.candidates())
        for p, v in zip(walk.points, walk.values, strict=True):
            direct.add(torch.from_numpy(p), float(v))
        assert direct.refit()
        expected = direct.predict()
    # Below its threshold the default (auto) map is the fast backend, bit for bit.
    assert torch.equal(result.mean, expected.mean)
    assert torch.equal(result.variance, expected.variance)
    assert result.hyperparameters == direct.hyperparameters()
    assert result.fit_ok and result.backend == "fast" and result.distinct == 40
    frame = result.frame()
    assert list(frame.columns) == ["x", "y", "mean", "variance"] and len(frame) == 150
    summary = result.summary()
    assert summary["positions"] == {"distinct": 40} and summary["backend"] == "fast"
    assert summary["hyperparameters"]["lengthscale_m"] == direct.hyperparameters().lengthscale


def test_many_positions_go_sparse_and_stay_close_to_the_exact_map(tmp_path):
    big = wifi_walk(n=600, seed=3)
    path = tmp_path / "big.csv"
    big.frame().to_csv(path, index=False)
    s = survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0), spacing=0.5)
    exact = map_survey(s, {"backend": "fast"})
    backend = recorded_model(s.workspace).backend
    sparse = map_survey(s, {"backend": {**backend.to_config(), "threshold": 200}})
    assert exact.backend == "fast" and sparse.backend == "sparse"
    rmse = float(((exact.mean - sparse.mean) ** 2).mean().sqrt())
    spread = float(exact.mean.std())
    assert rmse < 0.05 * spread, (rmse, spread)


def test_the_default_model_fits_the_workspace():
    from adaptsamp.workspace import Workspace

    small = Workspace()  # 150 candidates: fewer than the sparse map's default inducing points
    config = recorded_model(small)
    assert config.backend.name == "auto" and config.backend.options["inducing"] == 149
    built = map_for(config, small)
    assert isinstance(built, AutoMap) and built.learn == "bound"


def test_a_model_section_chooses_the_backend(walk_survey):
    sparse = {"backend": {"name": "sparse", "inducing": 100, "learn": "bound"}}
    result = map_survey(walk_survey, sparse)
    assert result.backend == "sparse"
    direct = map_for(ModelConfig.model_validate(sparse), walk_survey.workspace)
    assert isinstance(direct, SparseGPMap)


@pytest.mark.parametrize(
    ("model", "message"),
    [
        ({"backend": "nope"}, "model.backend: unknown map_backend 'nope'"),
        ({"refit_every": 0}, "model.refit_every: must be > 0"),
        ({"backend": {"name": "sparse", "inducing": 500}}, "model.backend.inducing: 500"),
    ],
)
def test_a_bad_model_section_is_named_at_its_key(walk_survey, model, message):
    with pytest.raises(ConfigError) as err:
        map_survey(walk_survey, model)
    assert str(err.value).startswith(message), str(err.value)
