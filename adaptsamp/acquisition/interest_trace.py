"""The reduction of the interest area's covariance trace that measurements bring.

The standard information of adaptive informative path planning: the map's
*interest area* ``A`` is the candidates whose upper confidence bound reaches a
threshold, ``mu(x) + beta * sigma(x) >= threshold`` (all candidates if none
does), and a set ``X`` of measurements is worth what it takes off the trace of
the posterior covariance over ``A``::

    trace(S_AX (S_XX + s^2 I)^-1 S_XA)

with ``S`` the current posterior covariance (the pending points of the other
robots counted as measured) and ``s^2`` one measurement's noise. It is exact: a
GP's posterior covariance at fixed hyperparameters does not depend on the values
measured. Its sum over the interest area is additive in the sense that
matters to planners (a path's value is comparable across path lengths).

:class:`InterestTrace` is the BoTorch acquisition function over single
candidates (so a variant's one-step choice works), and its
:meth:`InterestTrace.path_information` scores whole paths in one batch
(:class:`InterestTraceInformation`, one Cholesky factor per path).
:class:`PosteriorCovariance` gives the posterior covariance between point sets:
in closed form from the fast backend's Cholesky factor, and from any BoTorch
model's joint posterior otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.models.model import Model
from torch import Tensor

from adaptsamp.acquisition.path_information import PathAcquisition, PathInformation
from adaptsamp.models import ReplicatedGP
from adaptsamp.models.map_model import MapModel
from adaptsamp.options import Magnitude, NonNegativeWeight
from adaptsamp.workspace import DTYPE

#: Points of one joint posterior the generic covariance asks a model for at once.
JOINT_POINTS = 1024
#: Relative jitter on each measurement block's diagonal: keeps a path that measures one
#: point twice (or two points a hair apart) factorisable at tiny noise.
JITTER = 1e-12


def measurement_noise(model: Model) -> float:
    """One measurement's noise variance (raw units^2) of a map's BoTorch model."""
    if isinstance(model, MapModel):
        return model.noise
    measurement = getattr(model, "measurement_noise", None)
    if measurement is not None:
        return float(measurement)
    likelihood: Any = model.likelihood
    return float(likelihood.noise.mean())


class PosteriorCovariance:
    """The posterior covariance between point sets of one map, pending points measured.

    On the fast backend's model (:class:`~adaptsamp.models.ReplicatedGP`) it is
    closed form, ``S(P, Q) = k(P, Q) - U_P^T U_Q`` with ``U`` the Cholesky-solved
    kernel columns (and the pending points' rows); on any other BoTorch model it
    is read from the model's joint posterior.

    Args:
        model: The map's BoTorch model (raw units, points in metres).
        pending: `p x d` Tensor of points counted as measured (with the model's noise),
            or None.
    """

    def __init__(self, model: Model, pending: Tensor | None = None) -> None:
        self.model = model
        self.noise = measurement_noise(model)
        self.fast = isinstance(model, ReplicatedGP)
        self._pending: Tensor | None = None
        self._pending_chol: Tensor | None = None
        if pending is not None and pending.shape[0]:
            pending = pending.to(DTYPE)
            G = self._base_cross(pending, pending)
            self._pending = pending
            self._pending_chol = _cholesky(G + self.noise * torch.eye(len(pending), dtype=DTYPE))

    # The map alone -------------------------------------------------------------
    def _normalised(self, P: Tensor) -> Tensor:
        m = self.model
        assert isinstance(m, ReplicatedGP)
        return (P.to(DTYPE) - m.lower) / m.extent

    def _prior(self, P: Tensor, Q: Tensor) -> Tensor:
        """The fast model's prior covariance, raw units (any batch shape)."""
        m = self.model
        assert isinstance(m, ReplicatedGP)
        return m.y_std**2 * m._kernel(self._normalised(P), self._normalised(Q))

    def _map_factor(self, P: Tensor) -> Tensor:
        """`n x |P|`: the fast model's ``y_std L^-1 k(T, P)``."""
        m = self.model
        assert isinstance(m, ReplicatedGP)
        K = m._kernel(m.train_points, self._normalised(P))
        return m.y_std * torch.linalg.solve_triangular(m.chol, K, upper=False)

    def _base_cross(self, P: Tensor, Q: Tensor) -> Tensor:
        """`|P| x |Q|` covariance of the map alone."""
        if self.fast:
            return self._prior(P, Q) - self._map_factor(P).T @ self._map_factor(Q)
        blocks = []
        step = max(1, JOINT_POINTS - len(P))
        with torch.no_grad():
            for chunk in Q.split(step):
                both = torch.cat([P, chunk]).to(DTYPE)
                cov = self.model.posterior(both).mvn.covariance_matrix  # type: ignore[attr-defined]
                blocks.append(cov[: len(P), len(P) :])
        return torch.cat(blocks, dim=-1)

    def _base_joint(self, X: Tensor) -> Tensor:
        """`b x m x m` covariance of the map alone at `b x m x d` points."""
        if self.fast:
            F = self._map_factor(X.reshape(-1, X.shape[-1]))
            F = F.reshape(F.shape[0], *X.shape[:2]).permute(1, 0, 2)  # b x n x m
            return self._prior(X, X) - F.transpose(-1, -2) @ F
        with torch.no_grad():
            return self.model.posterior(X.to(DTYPE)).mvn.covariance_matrix  # type: ignore[attr-defined]

    # With the pending points ---------------------------------------------------
    def _pending_factor(self, P: Tensor) -> Tensor | None:
        """`p x |P|`: ``L_G^-1 S(D, P)`` for the pending points ``D``, or None."""
        if self._pending is None:
            return None
        assert self._pending_chol is not None
        S = self._base_cross(self._pending, P)
        return torch.linalg.solve_triangular(self._pending_chol, S, upper=False)

    def __call__(self, P: Tensor, Q: Tensor) -> Tensor:
        """`|P| x |Q|` posterior covariance between `P x d` and `Q x d` points."""
        S = self._base_cross(P.to(DTYPE), Q.to(DTYPE))
        Wp, Wq = self._pending_factor(P), self._pending_factor(Q)
        return S if Wp is None or Wq is None else S - Wp.T @ Wq

    def joint(self, X: Tensor) -> Tensor:
        """`b x m x m` posterior covariance within each of `b x m x d` point sets."""
        S = self._base_joint(X.to(DTYPE))
        W = self._pending_factor(X.reshape(-1, X.shape[-1]))
        if W is None:
            return S
        W = W.reshape(W.shape[0], *X.shape[:2]).permute(1, 0, 2)
        return S - W.transpose(-1, -2) @ W

    def prior(self, P: Tensor, Q: Tensor) -> Tensor:
        """The fast model's prior covariance between point sets (any batch shape)."""
        return self._prior(P, Q)

    def factor(self, P: Tensor) -> Tensor:
        """`r x |P|` on the fast model: ``U_P`` with ``S(P, Q) = prior(P, Q) - U_P^T U_Q``."""
        F = self._map_factor(P.to(DTYPE))
        W = self._pending_factor(P)
        return F if W is None else torch.cat([F, W])

    def variance(self, P: Tensor) -> Tensor:
        """`|P|` posterior variances."""
        return self.joint(P.reshape(-1, 1, P.shape[-1])).reshape(-1)

    def to(self, Q: Tensor) -> Callable[[Tensor], Tensor]:
        """``P -> self(P, Q)`` for fixed `Q x d` points, their side of the factors kept."""
        Q = Q.to(DTYPE)
        Wq = self._pending_factor(Q)
        if not self.fast:
            return lambda P: self(P, Q)
        Fq = self._map_factor(Q)

        def cross(P: Tensor) -> Tensor:
            P = P.to(DTYPE)
            S = self._prior(P, Q) - self._map_factor(P).T @ Fq
            Wp = self._pending_factor(P)
            return S if Wp is None or Wq is None else S - Wp.T @ Wq

        return cross


def _cholesky(M: Tensor) -> Tensor:
    """The lower Cholesky factor of (batches of) ``M``, with a jitter where it fails."""
    L, info = torch.linalg.cholesky_ex(M)
    if bool((info != 0).any()):
        scale = M.diagonal(dim1=-2, dim2=-1).abs().amax(-1).clamp_min(1e-300)
        eye = torch.eye(M.shape[-1], dtype=M.dtype)
        for power in range(-10, -2):
            L, info = torch.linalg.cholesky_ex(M + (10.0**power) * scale[..., None, None] * eye)
            if not bool((info != 0).any()):
                break
    return L


def _kept(buffer: Tensor, used: int, rows: Tensor) -> Tensor:
    """``buffer`` (its first ``used`` rows kept) with ``rows`` written after them, grown
    to twice the size needed when full."""
    need = used + len(rows)
    if need > len(buffer) or buffer.shape[1:] != rows.shape[1:]:
        grown = torch.zeros(2 * need, *rows.shape[1:], dtype=rows.dtype)
        if used:
            grown[:used] = buffer[:used]
        buffer = grown
    buffer[used:need] = rows
    return buffer


class InterestTraceInformation(PathInformation):
    """The interest area's covariance-trace reduction of batches of paths (exact).

    Paths a planner compares share most of their points (a tree's branches, a
    population's routes), so each distinct point's covariance with the interest
    area (and, on the fast backend, its factor column) is computed once and
    kept for the map this information belongs to.

    Args:
        covariance: The map's posterior covariance (pending points measured).
        area: `a x d` Tensor, the interest area's points.
    """

    def __init__(self, covariance: PosteriorCovariance, area: Tensor) -> None:
        self.covariance = covariance
        self.area = area.to(DTYPE)
        self.noise = covariance.noise
        self._cross = covariance.to(self.area)
        self._index: dict[tuple[float, ...], int] = {}
        # Kept rows, in buffers that double as they fill (a cat per call would copy all).
        self._rows = torch.zeros(0, len(self.area), dtype=DTYPE)
        self._factors = torch.zeros(0, 0, dtype=DTYPE)  # k x r: each point's factor column

    def _lookup(self, flat: Tensor) -> Tensor:
        """`k` indices of ``flat``'s points into the kept rows, new points computed."""
        keys = [tuple(p) for p in flat.tolist()]
        new: dict[tuple[float, ...], int] = {}
        for key in keys:
            if key not in self._index and key not in new:
                new[key] = len(self._index) + len(new)
        if new:
            fresh = torch.tensor(list(new), dtype=DTYPE).reshape(len(new), -1)
            start = len(self._index)
            self._rows = _kept(self._rows, start, self._cross(fresh))
            if self.covariance.fast:
                self._factors = _kept(self._factors, start, self.covariance.factor(fresh).T)
            self._index.update(new)
        return torch.tensor([self._index[key] for key in keys], dtype=torch.long)

    def __call__(self, points: Tensor) -> Tensor:
        """`b` Tensor: ``trace(S_AX (S_XX + s^2 I)^-1 S_XA)`` of each path's `m x d` points."""
        b, m, d = points.shape
        points = points.to(DTYPE)
        index = self._lookup(points.reshape(b * m, d))
        cross = self._rows[index].reshape(b, m, -1)
        if self.covariance.fast:
            F = self._factors[index].reshape(b, m, -1).transpose(-1, -2)  # b x r x m
            joint = self.covariance.prior(points, points) - F.transpose(-1, -2) @ F
        else:
            joint = self.covariance.joint(points)  # b x m x m
        diag = joint.diagonal(dim1=-2, dim2=-1)
        jitter = JITTER * diag.abs().amax(-1, keepdim=True).clamp_min(1e-300)
        joint = joint + torch.diag_embed((self.noise + jitter).expand(b, m))
        L = _cholesky(joint)
        # trace((S_XX + s^2 I)^-1 S_XA S_AX): the m x m Gram of the rows, then small solves.
        gram = cross @ cross.transpose(-1, -2)  # b x m x m
        return torch.cholesky_solve(gram, L).diagonal(dim1=-2, dim2=-1).sum(-1)


class InterestTrace(AcquisitionFunction, PathAcquisition):
    """What one measurement at ``x`` takes off the covariance trace of the interest area.

    The interest area is the candidates with ``mu + beta * sigma >= threshold`` on
    the current map (the pending points measured); all candidates if none is.

    Args:
        model: The map's BoTorch model.
        candidates: `c x d` Tensor of the candidate set.
        pending: `p x d` Tensor of points the other robots are yet to measure at, or None.
        threshold: The level (the field's units) the upper confidence bound must reach
            for a candidate to be of interest, in [-1e12, 1e12].
        beta: Weight of the posterior standard deviation in that bound, in [0, 1e6].
    """

    def __init__(
        self,
        model: Model,
        candidates: Tensor,
        pending: Tensor | None = None,
        *,
        threshold: Magnitude = 0.4,
        beta: NonNegativeWeight = 1.0,
    ) -> None:
        super().__init__(model)
        covariance = PosteriorCovariance(model, pending)
        candidates = candidates.to(DTYPE)
        with torch.no_grad():
            mean = torch.cat(
                [
                    model.posterior(c.unsqueeze(-2)).mean.reshape(-1)  # type: ignore[attr-defined]
                    for c in candidates.split(JOINT_POINTS)
                ]
            )
        std = covariance.variance(candidates).clamp_min(0.0).sqrt()
        interest = mean + beta * std >= threshold
        self.interest = interest if bool(interest.any()) else torch.ones_like(interest)
        self.information = InterestTraceInformation(covariance, candidates[self.interest])

    def forward(self, X: Tensor) -> Tensor:
        """`batch` Tensor: the trace reduction of each `batch x q x d` set of measurements."""
        return self.information(X)

    def path_information(self) -> PathInformation:
        """The exact, batched information of whole paths on this map."""
        return self.information
