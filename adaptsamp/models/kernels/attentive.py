"""The attentive kernel: squared exponentials of several lengthscales, mixed by where a point is.

``k(q, q') = sigma_f^2 z(q).z(q') sum_i z_i(q) z_i(q') exp(-|q - q'|^2 / (2 l_i^2))``
(Chen, Khardon and Liu 2022, "AK: Attentive Kernel for Information Gathering"; PyPolo's
``AttentiveKernel``): ``z(q)`` is a small network's softmax over the ``M`` primitive
lengthscales ``l_i``, scaled to unit length. The products ``z_i(q) z_i(q')`` choose the
lengthscale by where the two points are (a short one on a ridge, a long one on a plain),
and ``z(q).z(q')`` lets the field change abruptly where the network's attention does (a
coast). Each term is a product of positive semi-definite kernels, so ``k`` is one;
``k(q, q) = sigma_f^2``.

Here the primitives are ``l_i = l_0 r_i``, ``r_i`` evenly spaced from ``1 / ratio`` to 1
(PyPolo fixes them on the unit square; here ``l_0``, the longest, is learned as the map's
lengthscale, with its prior, and the ratios are fixed). The network is ``d -> hidden ->
hidden -> M``, ``tanh`` between its layers, its weights learned with the rest under a
Normal(0, 1) prior each, from a seeded random start (a start with every weight 0 is a
saddle). The map's hyperparameters carry each weight ``w`` as ``exp(w)``
(``attention_1``, ...; the fits work in logs, which are the weights), so the kernel
learns on every backend that learns :attr:`Hyperparameters.extra`.

The closed form is in the points (:attr:`~MapKernel.located`): the fast backend computes
the covariances and the likelihood's gradient in numpy (:meth:`Attentive.gradients_between`),
the gradient taken back through the small network by torch's autograd.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any

import numpy as np
import torch
from gpytorch.kernels import Kernel
from gpytorch.priors import NormalPrior
from numpy.typing import NDArray
from pydantic import Field
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.kernels.map_kernel import (
    MapKernel,
    SquaredDistances,
    lengthscale_options,
    scaled,
)
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.options import Seed

Array = NDArray[np.float64]
#: The map's input axes.
AXES = 2
Primitives = Annotated[int, Field(strict=True, ge=2, le=16)]
Hidden = Annotated[int, Field(strict=True, ge=2, le=32)]
Ratio = Annotated[float, Field(gt=1.0, le=1e3, allow_inf_nan=False)]


def layer_shapes(hidden: int, primitives: int) -> list[tuple[int, ...]]:
    """The network's parameters in order: each layer's `out x in` weights, then its biases."""
    shapes: list[tuple[int, ...]] = []
    for fan_in, fan_out in ((AXES, hidden), (hidden, hidden), (hidden, primitives)):
        shapes += [(fan_out, fan_in), (fan_out,)]
    return shapes


def primitive_ratios(primitives: int, ratio: float) -> Array:
    """`M` primitive lengthscales over the longest: evenly spaced from ``1 / ratio`` to 1."""
    return np.linspace(1.0 / ratio, 1.0, primitives)


def attention(weights: Any, points: Any, shapes: list[tuple[int, ...]]) -> Any:
    """`... x M` unit-length attention ``z`` at `... x d` ``points`` (numpy, or torch with
    ``weights`` a Tensor), the network's parameters flattened in :func:`layer_shapes`' order."""
    xp: Any = torch if isinstance(points, Tensor) else np
    layers, at = [], 0
    for shape in shapes:
        size = math.prod(shape)
        layers.append(weights[at : at + size].reshape(shape))
        at += size
    h = points
    for k in range(0, len(layers), 2):
        h = h @ layers[k].T + layers[k + 1]
        if k < len(layers) - 2:
            h = xp.tanh(h)
    h = h - h.max(-1, keepdims=True) if xp is np else h - h.amax(-1, keepdim=True)
    e = xp.exp(h)
    z = e / e.sum(-1, keepdims=True) if xp is np else e / e.sum(-1, keepdim=True)
    norm = xp.sqrt((z * z).sum(-1))
    return z / norm[..., None]


def primitive_correlations(lengths: Any, sqdist: Any) -> list[Any]:
    """``B_i = exp(-s / (2 l_i^2))`` of each of the `M` primitive ``lengths``, numpy or torch,
    of ``sqdist``'s shape."""
    exp = torch.exp if isinstance(sqdist, Tensor) else np.exp
    return [exp(-0.5 * sqdist / length**2) for length in lengths]


def attentive_terms(za: Any, zb: Any, primitives: list[Any], pairwise: bool) -> tuple[Any, Any]:
    """``S = z_a.z_b`` and ``Q = sum_i z_ai z_bi B_i``, so that ``k = sigma_f^2 S Q``.

    Args:
        za: `... x n x M` (``pairwise``) or `... x M` attentions of the first points.
        zb: `... x m x M` (``pairwise``) or `... x M` attentions of the second points.
        primitives: The `M` ``B_i`` (:func:`primitive_correlations`): `... x n x m`
            (``pairwise``) or `...`.
        pairwise: Every first point against every second (else elementwise, broadcast).
    """
    mixture: Any = 0.0
    for i, B in enumerate(primitives):
        a, b = za[..., i], zb[..., i]
        both = a[..., :, None] * b[..., None, :] if pairwise else a * b
        mixture = mixture + both * B
    if pairwise:
        swapped = zb.transpose(-1, -2) if isinstance(zb, Tensor) else np.swapaxes(zb, -1, -2)
        similarity = za @ swapped
    else:
        similarity = (za * zb).sum(-1)
    return similarity, mixture


def attentive_covariance(
    outputscale: Any, lengths: Any, za: Any, zb: Any, sqdist: Any, pairwise: bool
) -> Any:
    """``sigma_f^2 z_a.z_b sum_i z_ai z_bi exp(-s / (2 l_i^2))``, numpy or torch.

    Args:
        outputscale: ``sigma_f^2``.
        lengths: `M` primitive lengthscales.
        za: `... x n x M` (``pairwise``) or `... x M` attentions of the first points.
        zb: `... x m x M` (``pairwise``) or `... x M` attentions of the second points.
        sqdist: `... x n x m` (``pairwise``) or `...` squared distances.
        pairwise: Every first point against every second (else elementwise, broadcast).
    """
    primitives = primitive_correlations(lengths, sqdist)
    similarity, mixture = attentive_terms(za, zb, primitives, pairwise)
    return outputscale * similarity * mixture


class AttentiveKernel(Kernel):
    """GPyTorch's side of :class:`Attentive` (unit signal variance; a ``ScaleKernel`` adds
    it). Its lengthscale is ``l_0``, the longest primitive; ``raw_weights`` the network's
    parameters, flattened.

    Args:
        primitives: ``M``, the primitive lengthscales.
        hidden: The width of the network's two hidden layers.
        ratio: The longest primitive over the shortest.
        start: The network's starting parameters (flattened).
        weights_prior: A prior on each of the network's parameters, or None.
        kwargs: Passed on to GPyTorch's ``Kernel`` (the lengthscale's prior and constraint).
    """

    has_lengthscale = True
    is_stationary = False

    def __init__(
        self,
        primitives: int,
        hidden: int,
        ratio: float,
        start: Tensor,
        weights_prior: Any = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.shapes = layer_shapes(hidden, primitives)
        self.register_buffer("ratios", torch.from_numpy(primitive_ratios(primitives, ratio)))
        self.register_parameter("raw_weights", torch.nn.Parameter(start.clone()))
        if weights_prior is not None:
            self.register_prior("weights_prior", weights_prior, "raw_weights")

    def forward(self, x1: Tensor, x2: Tensor, diag: bool = False, **params: Any) -> Tensor:
        """The correlations of `... x n x d` ``x1`` and `... x m x d` ``x2``."""
        z1 = attention(self.raw_weights, x1, self.shapes)
        z2 = attention(self.raw_weights, x2, self.shapes)
        lengths = self.lengthscale.reshape(()) * self.ratios
        if diag:
            sq = ((x1 - x2) ** 2).sum(-1)
            return attentive_covariance(1.0, lengths, z1, z2, sq, pairwise=False)
        sq = ((x1.unsqueeze(-2) - x2.unsqueeze(-3)) ** 2).sum(-1)
        return attentive_covariance(1.0, lengths, z1, z2, sq, pairwise=True)


@dataclass(frozen=True)
class Attentive(MapKernel):
    """The attentive kernel (AK): squared exponentials of ``primitives`` lengthscales mixed by a
    learned attention over the workspace (non-stationary; every backend but the lattice's).

    Args:
        primitives: ``M``, the primitive lengthscales, in [2, 16].
        hidden: The width of the attention network's two hidden layers, in [2, 32].
        ratio: The longest primitive lengthscale over the shortest, in (1, 1000].
        seed: The seed of the network's random start.
    """

    primitives: Primitives = 8
    hidden: Hidden = 8
    ratio: Ratio = 50.0
    seed: Seed = 0
    stationary = False
    located = True

    @cached_property
    def shapes(self) -> list[tuple[int, ...]]:
        """The network's parameter shapes (:func:`layer_shapes`)."""
        return layer_shapes(self.hidden, self.primitives)

    @cached_property
    def weight_names(self) -> tuple[str, ...]:
        """The names of the network's parameters as the map's hyperparameters carry them."""
        count = sum(math.prod(s) for s in self.shapes)
        return tuple(f"attention_{j + 1}" for j in range(count))

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """``lengthscale`` (``l_0``), ``outputscale``, then ``attention_1`` ... (``exp`` of each
        of the network's parameters)."""
        return ("lengthscale", "outputscale", *self.weight_names)

    @cached_property
    def start(self) -> Array:
        """The network's seeded starting parameters (PyTorch's ``Linear`` initialisation:
        uniform in ``+-1/sqrt(fan_in)``), within the box of their logs."""
        rng = np.random.default_rng(self.seed)
        parts = []
        for weights, biases in zip(self.shapes[::2], self.shapes[1::2], strict=True):
            bound = 1.0 / math.sqrt(weights[1])  # the layer's fan-in
            parts += [
                rng.uniform(-bound, bound, math.prod(weights)),
                rng.uniform(-bound, bound, biases),
            ]
        return np.concatenate(parts)

    def initial_hyperparameters(self, base: Hyperparameters) -> Hyperparameters:
        """``base``'s lengthscale and signal variance, the network at its seeded start (or at
        ``base``'s own values of it)."""
        given = dict(base.extra)
        start = np.exp(self.start)
        values = [given.get(n, float(v)) for n, v in zip(self.weight_names, start, strict=True)]
        return self.hyperparameters([base.lengthscale, base.outputscale, *values], base.noise)

    @cached_property
    def _ratios(self) -> Array:
        return primitive_ratios(self.primitives, self.ratio)

    def weights(self, hp: Hyperparameters) -> Array:
        """The network's parameters (the logs of ``hp``'s ``attention_j``)."""
        return np.log([v for _, v in hp.extra])

    def covariance_between(
        self, hp: Hyperparameters, sqdist: SquaredDistances, a: Any, b: Any
    ) -> SquaredDistances:
        """``k(a, b)`` from the attention at `n x d` ``a`` and `m x d` ``b`` (either a single
        `d` point) and their squared distances."""
        w: Any = self.weights(hp)
        ratios: Any = self._ratios
        if isinstance(sqdist, Tensor):
            w = torch.as_tensor(w, dtype=sqdist.dtype)
            ratios = torch.as_tensor(ratios, dtype=sqdist.dtype)
        za, zb = attention(w, a, self.shapes), attention(w, b, self.shapes)
        pairwise = a.ndim >= 2 and b.ndim >= 2
        lengths = hp.lengthscale * ratios
        return attentive_covariance(hp.outputscale, lengths, za, zb, sqdist, pairwise)  # type: ignore[no-any-return]

    def covariance_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> tuple[Array, Callable[[Array], Array]]:
        """``K`` and the gradients in ``l_0``, ``sigma_f^2`` and each of the network's
        parameters (whose log-parameter is the parameter itself; ``W`` symmetric), the
        primitives' ``B_i`` computed once for both.

        With ``S = Z Z^T``, ``B_i = exp(-s / (2 l_i^2))`` and ``Q = sum_i z_i z_i^T * B_i``
        (``K = sigma_f^2 S * Q``): ``d / d log l_0 = sigma_f^2 sum_i z_i^T (W * S * B_i * s)
        z_i / l_i^2`` and ``d / d z_a = 2 sigma_f^2 sum_b W_ab (Q_ab z_b + S_ab z_b * B_ab)``,
        taken back through the network by one of torch's backward passes (its `m x M`
        attention only: the `m x m` parts are numpy).

        Raises:
            ValueError: Without the points.
        """
        if points is None:
            raise ValueError("the attentive kernel's gradient needs the points")
        z = attention(self.weights(hp), points, self.shapes)
        lengths = hp.lengthscale * self._ratios
        primitives = primitive_correlations(lengths, sqdist)
        # Two arrays, as covariance_between's attentions are (z @ z.T is syrk's bits).
        S, Q = attentive_terms(z, z.copy(), primitives, pairwise=True)
        K = hp.outputscale * S * Q

        def gradients(W: Array) -> Array:
            w = torch.tensor(self.weights(hp), dtype=torch.float64, requires_grad=True)
            zt = attention(w, torch.from_numpy(points), self.shapes)
            WS = W * S
            by_z = (W * Q) @ z
            by_length = 0.0
            for i, B in enumerate(primitives):
                zi = z[:, i]
                WSB = WS * B
                by_z[:, i] += WSB @ zi
                by_length += float(zi @ (WSB * sqdist) @ zi) / lengths[i] ** 2
            zt.backward(torch.from_numpy(2.0 * hp.outputscale * by_z))
            assert w.grad is not None
            head = [hp.outputscale * by_length, float(np.vdot(W, K))]
            return np.concatenate([head, w.grad.numpy()])

        return K, gradients

    def gradients_between(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array, points: Array | None
    ) -> Array:
        """``sum_ij W_ij dK_ij / d log theta`` for ``l_0``, ``sigma_f^2`` and each of the
        network's parameters (:meth:`covariance_with_gradients`)."""
        return self.covariance_with_gradients(hp, sqdist, points)[1](W)

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """Not a function of distances alone: :meth:`covariance_between` takes the points."""
        raise NotImplementedError("the attentive kernel needs the points: covariance_between")

    def base_module(self, **lengthscale: Any) -> Kernel:
        """:class:`AttentiveKernel` without a prior on its weights."""
        start = torch.from_numpy(self.start)
        return AttentiveKernel(self.primitives, self.hidden, self.ratio, start, **lengthscale)

    def module(self, use_priors: bool = True) -> Kernel:
        """``ScaleKernel(AttentiveKernel)``, with the weights' Normal prior if ``use_priors``."""
        prior = NormalPrior(0.0, P.WEIGHT_PRIOR_SCALE) if use_priors else None
        base = AttentiveKernel(
            self.primitives,
            self.hidden,
            self.ratio,
            torch.from_numpy(self.start),
            weights_prior=prior,
            **lengthscale_options(use_priors),
        )
        return scaled(base, use_priors)

    def load(self, module: Kernel, hp: Hyperparameters) -> None:
        """``l_0``, the signal variance and the network's parameters."""
        super().load(module, hp)
        with torch.no_grad():
            module.base_kernel.raw_weights.copy_(torch.from_numpy(self.weights(hp)))  # type: ignore[union-attr]

    def read(self, module: Kernel, noise: float) -> Hyperparameters:
        """``l_0``, the signal variance and ``exp`` of each of the network's parameters."""
        weights = module.base_kernel.raw_weights.detach()  # type: ignore[union-attr]
        base = super().read(module, noise)
        values = [math.exp(float(w)) for w in weights]
        return self.hyperparameters([base.lengthscale, base.outputscale, *values], noise)
