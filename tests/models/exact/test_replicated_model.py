"""The fast path's BoTorch model against SingleTaskGP, over random replication patterns.

Two references: a ``SingleTaskGP`` on the distinct points with fixed noise
``train_Yvar = s^2 / n_i`` and no outcome transform (built here from stock
BoTorch/GPyTorch parts), and the map's own model, :func:`build_gp` on every
replicated measurement (homoskedastic noise, ``Standardize``).
"""

from __future__ import annotations

import math

import pytest
import torch
from botorch.exceptions.errors import DeprecationError
from botorch.models import SingleTaskGP
from botorch.models.transforms.input import Normalize
from botorch.sampling.normal import SobolQMCNormalSampler
from gpytorch.kernels import RBFKernel, ScaleKernel
from gpytorch.means import ConstantMean
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from torch import Tensor

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import GPMap, Hyperparameters, build_gp, set_hyperparameters
from adaptsamp.models.single_task import square_bounds
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
TOL = {"rtol": 1e-6, "atol": 1e-6}
EXAMPLES = settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def filled_map(counts: list[int], seed: int, hp: Hyperparameters) -> tuple[GPMap, Tensor, Tensor]:
    """A fast map of ``len(counts)`` distinct points measured ``counts[i]`` times each."""
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    points = torch.rand(len(counts), 2, generator=g, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    X = torch.cat([p.expand(n, 2) for p, n in zip(points, counts, strict=True)])
    X = X[torch.randperm(len(X), generator=g)]  # replicates arrive in any order
    Y = field(X, generator=g)
    m = GPMap(WS.bounds, WS.candidates())
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    m.hp = hp
    return m, X, Y


def fixed_noise_reference(m: GPMap) -> SingleTaskGP:
    """SingleTaskGP on the distinct points, ``train_Yvar = s^2 / n_i``, raw units."""
    data, st_ = m.data, m.standardized()
    y_var = st_.y_std**2
    noise = torch.as_tensor(y_var * m.hp.noise / data.counts, dtype=D).unsqueeze(-1)
    gp = SingleTaskGP(
        torch.as_tensor(data.raw_points, dtype=D),
        torch.as_tensor(data.means, dtype=D).unsqueeze(-1),
        noise,
        mean_module=ConstantMean(),
        covar_module=ScaleKernel(RBFKernel()),
        input_transform=Normalize(d=2, bounds=square_bounds(WS.bounds)),
        outcome_transform=None,
    ).to(D)
    gp.covar_module.base_kernel.lengthscale = m.hp.lengthscale
    gp.covar_module.outputscale = m.hp.outputscale * y_var
    gp.mean_module.constant.data.fill_(st_.y_mean)
    return gp.eval()


def every_measurement_reference(m: GPMap, X: Tensor, Y: Tensor) -> SingleTaskGP:
    """The map's model: build_gp on every replicated measurement."""
    gp = build_gp(X, Y.unsqueeze(-1), WS.bounds)
    set_hyperparameters(gp, m.hp)
    return gp.eval()


def random_points(g: torch.Generator, batch: tuple[int, ...], q: int) -> Tensor:
    return torch.rand(*batch, q, 2, generator=g, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)


replication = st.lists(st.integers(1, 25), min_size=1, max_size=12)
batches = st.sampled_from([(), (4,), (2, 3)])
hyperparameters = st.builds(
    Hyperparameters,
    lengthscale=st.floats(0.06, 0.5),
    outputscale=st.floats(0.3, 3.0),
    noise=st.floats(1e-3, 0.1),
)


def assert_same_posterior(a, b) -> None:
    torch.testing.assert_close(a.mean, b.mean, **TOL)
    torch.testing.assert_close(a.variance, b.variance, **TOL)


@EXAMPLES
@given(replication, st.integers(0, 2**16), hyperparameters, batches, st.sampled_from([1, 3]))
def test_posterior_equals_both_references(counts, seed, hp, batch, q):
    m, X, Y = filled_map(counts, seed, hp)
    model = m.model()
    T = random_points(torch.Generator().manual_seed(seed + 1), batch, q)
    with torch.no_grad():
        post = model.posterior(T)
        assert post.mean.shape == (*batch, q, 1)
        assert_same_posterior(post, fixed_noise_reference(m).posterior(T))
        full = every_measurement_reference(m, X, Y).posterior(T)
        assert_same_posterior(post, full)
        if q > 1:
            cov = post.distribution.covariance_matrix
            torch.testing.assert_close(cov, full.distribution.covariance_matrix, **TOL)


@EXAMPLES
@given(replication, st.integers(0, 2**16), hyperparameters, batches, st.sampled_from([1, 3]))
def test_observation_noise_bool_and_tensor(counts, seed, hp, batch, q):
    m, X, Y = filled_map(counts, seed, hp)
    model = m.model()
    g = torch.Generator().manual_seed(seed + 2)
    T = random_points(g, batch, q)
    with torch.no_grad():
        # True: one new measurement's noise, as the every-measurement model has it.
        noisy = model.posterior(T, observation_noise=True)
        full = every_measurement_reference(m, X, Y).posterior(T, observation_noise=True)
        assert_same_posterior(noisy, full)
        latent = model.posterior(T)
        added = noisy.variance - latent.variance
        torch.testing.assert_close(added, torch.full_like(added, model.noise), **TOL)
        # A Tensor: added as given, in raw units (no outcome transform on either).
        noise = 0.1 + torch.rand(*batch, q, 1, generator=g, dtype=D)
        ours = model.posterior(T, observation_noise=noise)
        ref = fixed_noise_reference(m).posterior(T, observation_noise=noise)
        assert_same_posterior(ours, ref)
        torch.testing.assert_close(ours.variance - latent.variance, noise, **TOL)


@EXAMPLES
@given(replication, st.integers(0, 2**16), hyperparameters, st.sampled_from([1, 2]))
def test_fantasize_equals_the_every_measurement_model(counts, seed, hp, n_new):
    m, X, Y = filled_map(counts, seed, hp)
    g = torch.Generator().manual_seed(seed + 3)
    new = random_points(g, (5,), n_new)  # 5 t-batches of n_new points
    T = random_points(g, (), 7)
    fantasies = []
    for model in (m.model(), every_measurement_reference(m, X, Y)):
        sampler = SobolQMCNormalSampler(torch.Size([3]), seed=seed)
        fantasy = model.fantasize(new, sampler)
        assert fantasy.batch_shape == (3, 5)
        with torch.no_grad():
            fantasies.append(fantasy.posterior(T))
    assert_same_posterior(*fantasies)
    # The fantasies' own observation noise is still one measurement's.
    fantasy = m.model().fantasize(new, SobolQMCNormalSampler(torch.Size([3]), seed=seed))
    with torch.no_grad():
        added = (
            fantasy.posterior(T, observation_noise=True).variance - fantasy.posterior(T).variance
        )
    torch.testing.assert_close(added, torch.full_like(added, m.model().noise), **TOL)


@EXAMPLES
@given(replication, st.integers(0, 2**16), hyperparameters, st.sampled_from([1, 3]))
def test_gradients_through_x(counts, seed, hp, q):
    m, X, Y = filled_map(counts, seed, hp)
    T = random_points(torch.Generator().manual_seed(seed + 4), (4,), q)
    grads = []
    for model in (m.model(), every_measurement_reference(m, X, Y)):
        Tg = T.clone().requires_grad_(True)
        post = model.posterior(Tg)
        (post.mean.sum() + post.variance.sqrt().sum()).backward()
        grads.append(Tg.grad)
    assert bool(torch.isfinite(grads[0]).all())
    torch.testing.assert_close(grads[0], grads[1], rtol=1e-5, atol=1e-6)


def test_gradient_at_a_training_point_is_finite():
    m, X, Y = filled_map([3, 1, 4], 0, Hyperparameters(0.2, 1.0, 0.01))
    at = X[:1].unsqueeze(0).clone().requires_grad_(True)  # 1 x 1 x d, on a sample
    m.model().posterior(at).mean.sum().backward()
    ref = X[:1].unsqueeze(0).clone().requires_grad_(True)
    every_measurement_reference(m, X, Y).posterior(ref).mean.sum().backward()
    torch.testing.assert_close(at.grad, ref.grad, **TOL)


def test_condition_on_observations_and_model_shape():
    m, X, Y = filled_map([5, 1, 2, 7], 1, Hyperparameters(0.15, 1.3, 0.02))
    model, full = m.model(), every_measurement_reference(m, X, Y)
    assert model.num_outputs == 1 and model.batch_shape == torch.Size([])
    (inputs,) = model.train_inputs
    assert inputs.shape == (4, 2) and bool((inputs >= 0).all() and (inputs <= 1).all())
    torch.testing.assert_close(model.train_targets, torch.as_tensor(m.data.means))
    new_X = torch.tensor([[2.0, 3.0], [6.0, 11.0]], dtype=D)
    new_Y = torch.tensor([[-50.0], [-62.0]], dtype=D)
    T = WS.candidates()[::7]
    with torch.no_grad():
        full(T)  # GPyTorch conditions only after a prediction
        ours = model.condition_on_observations(new_X, new_Y).posterior(T)
        ref = full.condition_on_observations(new_X, new_Y).posterior(T)
    assert_same_posterior(ours, ref)
    assert model.subset_output([0]) is model


def test_unsupported_requests_fail_clearly():
    m, _, _ = filled_map([2, 2], 2, Hyperparameters(0.2, 1.0, 0.01))
    model, T = m.model(), WS.candidates()[:3].unsqueeze(-2)
    with pytest.raises(ValueError, match="one output"):
        model.posterior(T, output_indices=[1])
    with pytest.raises(ValueError, match="one output"):
        model.subset_output([0, 1])
    with pytest.raises(ValueError, match="batch_shape x q x 1"):
        model.posterior(T, observation_noise=torch.ones(3, 1, 2, dtype=D))
    with pytest.raises(DeprecationError):
        model.fantasize(T, SobolQMCNormalSampler(torch.Size([2])), observation_noise=True)
    # output_indices=[0] is the one output, not ignored.
    torch.testing.assert_close(model.posterior(T, output_indices=[0]).mean, model.posterior(T).mean)


def test_q1_posterior_does_not_build_the_exact_model():
    # The engine's every-sample case stays on the cached factorisation.
    m, _, _ = filled_map([3, 3, 1], 3, Hyperparameters(0.2, 1.0, 0.01))
    model = m.model()
    with torch.no_grad():
        model.posterior(WS.candidates().unsqueeze(-2))
        model.posterior(WS.candidates().unsqueeze(-2), observation_noise=True)
    assert "exact" not in vars(model)
    model.posterior(WS.candidates()[:2])
    assert "exact" in vars(model)


def test_noise_is_the_map_s_per_measurement_noise():
    m, _, _ = filled_map([4, 9], 4, Hyperparameters(0.2, 1.0, 0.01))
    y_var = m.standardized().y_std ** 2
    assert m.model().noise == pytest.approx(m.hyperparameters().noise)
    assert m.model().noise == pytest.approx(0.01 * y_var)
    assert math.isfinite(m.model().noise)
