"""The sparse model conditioned on observations: against the sparse posterior built from scratch.

Every check compares :meth:`SparseGP.condition_on_observations` (a low-rank change
of ``B^{-1}``) with the SGPR posterior formed afresh, densely, with the extra
observations among the map's own, at the same hyperparameters and standardisation.
"""

import numpy as np
import pytest
import torch
from botorch.sampling.normal import SobolQMCNormalSampler

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import ModelSettings, SparseGP, SparseGPMap
from adaptsamp.models.sparse.collapsed_bound import SparsePosterior
from adaptsamp.models.sparse.lattice import AxisIndex
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace((0.0, 20.0), (0.0, 20.0), 1.0)
C = WS.candidates()
FIELD = WiFiPathLoss(WS.bounds, source=(7.0, 12.0))
#: Off-candidate points (the model computes them) and unmeasured candidates (it looks them up).
QUERIES = torch.tensor(
    [[3.1, 4.2], [11.15, 16.3], [0.4, 19.9], [7.7, 7.7], [6.0, 9.0], [14.0, 3.0]], dtype=D
)
PENDING = torch.tensor([[3.3, 4.1], [10.5, 17.25], [15.0, 2.0]], dtype=D)
BELIEVED = torch.tensor([-40.0, -55.0, -48.0], dtype=D)
TOLERANCE = 1e-8


@pytest.fixture(scope="module")
def filled() -> SparseGPMap:
    g = torch.Generator().manual_seed(0)
    X = C[torch.randperm(len(C), generator=g)[:40]]
    X = torch.cat([X, X[:3]])
    Y = FIELD(X, generator=g)
    m = SparseGPMap(WS.bounds, C, ModelSettings(), inducing=100)
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    assert m.refit()
    for point in (QUERIES, PENDING):  # the checks need points the map did not measure
        assert not bool((point[:, None] == X[None]).all(-1).any())
    return m


def from_scratch(m: SparseGPMap, X: torch.Tensor, Y: torch.Tensor, noise=None):
    """Mean and covariance at QUERIES of the SGPR posterior refactorised with the map's data and
    ``Y`` at ``X`` (`n` each; ``noise`` raw units^2 per point, default one measurement's),
    densely: ``B = I + sum_j a_j a_j^T / s_j^2`` over every measurement."""
    post, data = m._current(), m.data
    y_mean, y_std = data.standardization()
    hp = post.hp
    points = np.concatenate([data.points, (X.numpy() - data.lower) / data.extent])
    A = np.stack([post.project(p) for p in points], axis=1)  # M x (m + n)
    Aq = np.stack([post.project(p) for p in (QUERIES.numpy() - data.lower) / data.extent], 1)
    extra = np.full(len(X), hp.noise) if noise is None else noise.numpy() / y_std**2
    precision = np.concatenate([data.counts / hp.noise, 1.0 / extra])
    values = np.concatenate([data.means, Y.numpy()]) - y_mean  # point means, raw
    B = np.eye(A.shape[0]) + (A * precision) @ A.T
    v = np.linalg.solve(B, A @ (precision * values))
    mean = y_mean + Aq.T @ v
    sq = ((QUERIES[:, None] - QUERIES[None]) ** 2).sum(-1).numpy() / data.extent**2
    prior = hp.outputscale * np.exp(-0.5 * sq / hp.lengthscale**2)
    cov = prior - Aq.T @ Aq + Aq.T @ np.linalg.solve(B, Aq)
    return mean, y_std**2 * cov


def check(model, mean: np.ndarray, cov: np.ndarray) -> None:
    with torch.no_grad():
        single = model.posterior(QUERIES.unsqueeze(-2))
        joint = model.posterior(QUERIES)
    np.testing.assert_allclose(single.mean.reshape(-1).numpy(), mean, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(
        single.variance.reshape(-1).numpy(), np.diag(cov), atol=TOLERANCE, rtol=0
    )
    np.testing.assert_allclose(joint.mean.reshape(-1).numpy(), mean, atol=TOLERANCE, rtol=0)
    full = joint.distribution.covariance_matrix.numpy()
    np.testing.assert_allclose(
        full - np.diag(np.diag(full)), cov - np.diag(np.diag(cov)), atol=TOLERANCE
    )


def test_the_reference_is_the_map_own_posterior_built_afresh(filled):
    """The dense reference is the map's SparsePosterior.build with the extra rows."""
    post, data = filled._current(), filled.data
    y_mean, y_std = data.standardization()
    points = np.concatenate([data.points, (PENDING.numpy() - data.lower) / data.extent])
    counts = np.concatenate([data.counts, np.ones(len(PENDING))])
    means = np.concatenate([data.means, BELIEVED.numpy()])
    built = SparsePosterior.build(
        post.hp, filled.lattice, AxisIndex.of(points), counts, means, filled.candidate_index
    )
    mean, cov = from_scratch(filled, PENDING, BELIEVED)
    check(SparseGP(built, filled.lower, filled.extent, y_mean, y_std), mean, cov)


def test_conditioning_is_the_posterior_refactorised_with_the_points(filled):
    model = filled.model()
    conditioned = model.condition_on_observations(PENDING, BELIEVED.unsqueeze(-1))
    check(conditioned, *from_scratch(filled, PENDING, BELIEVED))
    assert conditioned.batch_shape == torch.Size([]) and model.conditioning is None
    check(model, *from_scratch(filled, PENDING[:0], BELIEVED[:0]))  # unchanged


def test_conditioning_with_given_noise_and_on_a_measured_point(filled):
    measured = torch.from_numpy(filled.data.raw_points[:1])  # measured thrice already
    X = torch.cat([PENDING, measured])
    Y = torch.cat([BELIEVED, torch.tensor([-45.0], dtype=D)])
    noise = torch.tensor([0.5, 2.0, 0.1, 1.0], dtype=D)
    conditioned = filled.model().condition_on_observations(
        X, Y.unsqueeze(-1), noise=noise.unsqueeze(-1)
    )
    check(conditioned, *from_scratch(filled, X, Y, noise))


def test_conditioning_step_by_step_is_conditioning_once(filled):
    model = filled.model()
    stepwise = model
    for k in range(len(PENDING)):
        stepwise = stepwise.condition_on_observations(
            PENDING[k : k + 1], BELIEVED[k : k + 1].unsqueeze(-1)
        )
    assert stepwise.conditioning.num_points == 3
    check(stepwise, *from_scratch(filled, PENDING, BELIEVED))


def test_a_batch_of_points_and_of_values_is_a_batch_of_posteriors(filled):
    model = filled.model()
    X = torch.stack([PENDING, PENDING.flip(0) + 0.5])  # 2 x 3 x d
    Y = torch.stack([BELIEVED, BELIEVED - 3.0]).expand(4, 2, 3)  # 4 x 2 x 3
    Y = Y + torch.arange(4, dtype=D).reshape(4, 1, 1)
    conditioned = model.condition_on_observations(X, Y.unsqueeze(-1))
    assert conditioned.batch_shape == torch.Size([4, 2])
    with torch.no_grad():
        post = conditioned.posterior(QUERIES)
        single = conditioned.posterior(QUERIES.unsqueeze(-2).unsqueeze(-3).unsqueeze(-3))
    assert post.mean.shape == (4, 2, len(QUERIES), 1)
    assert single.mean.shape == (len(QUERIES), 4, 2, 1, 1)
    for s in range(4):
        for b in range(2):
            mean, cov = from_scratch(filled, X[b], Y[s, b])
            np.testing.assert_allclose(post.mean[s, b, :, 0].numpy(), mean, atol=TOLERANCE)
            np.testing.assert_allclose(
                post.distribution.covariance_matrix[s, b].numpy(), cov, atol=TOLERANCE
            )
            np.testing.assert_allclose(single.mean[:, s, b, 0, 0].numpy(), mean, atol=TOLERANCE)


def test_fantasies_are_posteriors_conditioned_on_their_draws(filled):
    model = filled.model()
    sampler = SobolQMCNormalSampler(sample_shape=torch.Size([3]), seed=1)
    X = PENDING.unsqueeze(0)  # 1 x 3 x d
    fantasies = model.fantasize(X, sampler)
    assert fantasies.batch_shape == torch.Size([3, 1])
    # The draws are the sampler's from the posterior at X, one measurement's noise included.
    with torch.no_grad():
        draws = sampler(model.posterior(X, observation_noise=True))  # 3 x 1 x 3 x 1
        post = fantasies.posterior(QUERIES)
    for s in range(3):
        mean, cov = from_scratch(filled, PENDING, draws[s, 0, :, 0])
        np.testing.assert_allclose(post.mean[s, 0, :, 0].numpy(), mean, atol=TOLERANCE)
        np.testing.assert_allclose(
            post.distribution.covariance_matrix[s, 0].numpy(), cov, atol=TOLERANCE
        )


def test_a_fantasy_model_conditions_again(filled):
    """What qMES with pending points does: fantasise, then condition the batch further."""
    model = filled.model()
    sampler = SobolQMCNormalSampler(sample_shape=torch.Size([2]), seed=2)
    fantasies = model.fantasize(PENDING[:2], sampler)  # batch 2
    more = fantasies.condition_on_observations(PENDING[2:], BELIEVED[2:].unsqueeze(-1))
    with torch.no_grad():
        draws = sampler(model.posterior(PENDING[:2], observation_noise=True))  # 2 x 2 x 1
        post = more.posterior(QUERIES)
    for s in range(2):
        Y = torch.cat([draws[s, :, 0], BELIEVED[2:]])
        mean, cov = from_scratch(filled, PENDING, Y)
        np.testing.assert_allclose(post.mean[s, :, 0].numpy(), mean, atol=TOLERANCE)
        np.testing.assert_allclose(
            post.distribution.covariance_matrix[s].numpy(), cov, atol=TOLERANCE
        )


def test_at_measured_candidates_the_kept_posterior_moves_by_the_same_terms(filled):
    """The map's lookup at a measured candidate (its residual informed by its data) changes
    by the conditioning's terms, as an unmeasured candidate's does."""
    model = filled.model()
    measured = torch.from_numpy(filled.data.raw_points[:2])
    plain = SparseGP(filled._current(), filled.lower, filled.extent, *filled.data.standardization())
    with torch.no_grad():
        kept = model.posterior(measured.unsqueeze(-2))
        computed = plain.posterior(measured.unsqueeze(-2))
        after = model.condition_on_observations(PENDING, BELIEVED.unsqueeze(-1))
        after_plain = plain.condition_on_observations(PENDING, BELIEVED.unsqueeze(-1))
        moved = after.posterior(measured.unsqueeze(-2))
        moved_plain = after_plain.posterior(measured.unsqueeze(-2))
    torch.testing.assert_close(
        moved.mean - kept.mean, moved_plain.mean - computed.mean, atol=1e-10, rtol=0
    )
    torch.testing.assert_close(
        moved.variance - kept.variance, moved_plain.variance - computed.variance, atol=1e-10, rtol=0
    )


def test_bad_shapes_are_refused(filled):
    model = filled.model()
    with pytest.raises(ValueError, match=r"Y must be a `batch_shape x 3 x 1` Tensor"):
        model.condition_on_observations(PENDING, BELIEVED)
    with pytest.raises(ValueError, match="noise must be"):
        model.condition_on_observations(PENDING, BELIEVED.unsqueeze(-1), noise=BELIEVED)
