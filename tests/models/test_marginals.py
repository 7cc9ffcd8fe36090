"""The acquisitions' contract with the map's model: a map's model answers it from its fast
path, any other BoTorch model through its posterior, with the same numbers."""

from __future__ import annotations

import pytest
import torch
from botorch.models import SingleTaskGP
from botorch.models.transforms.input import Normalize

from adaptsamp.acquisition import VARIANTS, Decision
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import GPMap, ModelSettings, SparseGPMap
from adaptsamp.models.map_model import MapModel
from adaptsamp.models.marginals import PosteriorMarginals, marginals, mean_and_variance
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
C = WS.candidates()


def filled(fmap, n: int = 30, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    X = C[torch.randperm(len(C), generator=g)[:n]]
    for x, y in zip(X, field(X, generator=g), strict=True):
        fmap.add(x, float(y))
        fmap.refit()
    return fmap, X


def plain_single_task_gp() -> SingleTaskGP:
    """A stock BoTorch model, none of the map's: only its posterior is known."""
    fmap, X = filled(GPMap(WS.bounds, C))
    Y = torch.stack([fmap.predict().mean[(x == C).all(-1)][0] for x in X]).unsqueeze(-1)
    return SingleTaskGP(X, Y, input_transform=Normalize(d=2, bounds=WS.bounds)).eval()


MAPS = {
    "fast": lambda: GPMap(WS.bounds, C),
    "fast, incremental": lambda: GPMap(WS.bounds, C, ModelSettings(refit_every=5)),
    "fast, matern": lambda: GPMap(WS.bounds, C, ModelSettings(kernel="matern32")),
    "sparse": lambda: SparseGPMap(WS.bounds, C, inducing=60),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MAPS))
@pytest.mark.parametrize("noise", [False, True])
def test_a_maps_model_answers_as_its_posterior_does(name, noise):
    model = filled(MAPS[name]())[0].model()
    assert isinstance(model, MapModel) and marginals(model) is model
    g = torch.Generator().manual_seed(1)
    off_grid = torch.rand(17, 1, 2, generator=g, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    for X in (C.unsqueeze(-2), off_grid):
        with torch.no_grad():
            mean, var = mean_and_variance(model, X, noise)
            ref_mean, ref_var = PosteriorMarginals(model).marginal(X, noise)
        assert mean.shape == var.shape == (X.shape[0],)
        torch.testing.assert_close(mean, ref_mean.squeeze(-1), rtol=0, atol=1e-12)
        torch.testing.assert_close(var, ref_var.squeeze(-1), rtol=0, atol=1e-12)


def test_any_botorch_model_is_read_through_its_posterior():
    gp = plain_single_task_gp()
    adapted = marginals(gp)
    assert isinstance(adapted, PosteriorMarginals) and adapted.model is gp
    with torch.no_grad():
        mean, var = mean_and_variance(gp, C.unsqueeze(-2), True)
        post = gp.posterior(C.unsqueeze(-2), observation_noise=True)
    torch.testing.assert_close(mean, post.mean.reshape(-1), rtol=0, atol=0)
    torch.testing.assert_close(var, post.variance.reshape(-1), rtol=0, atol=0)


#: Options a variant cannot do without.
REQUIRED = {"weighted": {"alpha": 0.5, "beta": 0.5}}


#: Every variant with an information function (a baseline run consults none).
INFORMED = [name for name in VARIANTS.names() if name != "baseline"]


@pytest.mark.slow
@pytest.mark.parametrize("variant", INFORMED)
def test_every_variant_works_on_a_plain_single_task_gp(variant):
    gp = plain_single_task_gp()
    decision = Decision(
        model=gp,
        candidates=C,
        allowed=torch.ones(len(C), dtype=torch.bool),
        position=torch.tensor([4.0, 7.0], dtype=D),
        pending=torch.zeros(0, 2, dtype=D),
    )
    built = VARIANTS.build({"name": variant, **REQUIRED.get(variant, {})})
    with torch.no_grad():
        scores = built.acquisition(decision)(C.unsqueeze(-2))
    assert scores.shape == (len(C),) and bool(torch.isfinite(scores).all())
    assert 0 <= built.choose(decision) < len(C)
