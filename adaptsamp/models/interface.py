"""The interface of a run's map: what the engine asks of any GP implementation."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from botorch.models.model import Model
from torch import Tensor

from adaptsamp.located import MISSING, LocatedError
from adaptsamp.models.kernels import DEFAULT_KERNEL, KERNELS, KernelSpec, MapKernel
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.options import Count, PositiveWeight, Switch
from adaptsamp.registry import Component

__all__ = ["KernelSpec"]  # a kernel as a config names it (models.kernels'), kept here too


@dataclass(frozen=True)
class ModelSettings:
    """What every map backend shares: how the GP re-learns its hyperparameters.

    Its signature is the one declaration of these options: the config's
    ``model:`` block takes its types, defaults and descriptions from it.

    Between scheduled fits a backend updates its posterior at the last
    hyperparameters (for the fast backend, rank-one steps of its factor) and
    re-learns early on a surprise: a measurement far outside its predictive
    distribution, or a loss per datum that has risen since the last fit.

    Args:
        use_priors: MAP fits with the hyperpriors (True) or pure maximum likelihood.
        refit_every: Re-learn after the first sample and then every ``k``-th one, in
            [1, 100000] (1: after every sample, the faithful setting).
        surprise_residual: Also re-learn when a new measurement's standardised
            residual ``|y - mu(x)| / sqrt(sigma^2(x) + s^2)`` under the current
            posterior exceeds this, in (0, 1e6] (None: never).
        surprise_loss: Also re-learn when the fit's loss per datum at the current
            hyperparameters has risen by more than this since the last fit, in
            (0, 1e6] (None: never).
        kernel: The GP's kernel, a name of :data:`~adaptsamp.models.kernels.KERNELS` or
            a mapping with its options: ``se`` (the squared exponential, the
            default), ``{name: matern, nu: 0.5 | 1.5 | 2.5}``, ``matern12``,
            ``matern32``, ``matern52``. The sparse backend (and ``auto``) takes only
            kernels that are products over axes (``se``).
    """

    use_priors: Switch = True
    refit_every: Count = 1
    surprise_residual: PositiveWeight | None = None
    surprise_loss: PositiveWeight | None = None
    kernel: KernelSpec = Component(DEFAULT_KERNEL)

    def __post_init__(self) -> None:
        if not isinstance(self.kernel, Component):  # a config's name or mapping
            object.__setattr__(self, "kernel", KERNELS.component(self.kernel))
        if isinstance(self.refit_every, bool) or not isinstance(self.refit_every, int):
            raise TypeError(f"refit_every must be a whole number, got {self.refit_every!r}")
        if self.refit_every < 1:
            raise ValueError(f"refit_every must be >= 1, got {self.refit_every}")
        for name in ("surprise_residual", "surprise_loss"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0 or None, got {value!r}")

    @property
    def map_kernel(self) -> MapKernel:
        """The kernel :attr:`kernel` names, built."""
        return KERNELS.build(self.kernel)

    @property
    def incremental(self) -> bool:
        """Whether some samples go without a fit (so the posterior is updated in between)."""
        return self.refit_every > 1

    def surprised(self, residual: float | None = None, loss_rise: float | None = None) -> bool:
        """Whether a standardised residual or a rise of the loss per datum calls for a refit."""
        r, lo = self.surprise_residual, self.surprise_loss
        return (r is not None and residual is not None and abs(residual) > r) or (
            lo is not None and loss_rise is not None and loss_rise > lo
        )

    def refit_due(self, num_samples: int) -> bool:
        """Whether the map re-learns its hyperparameters once it holds ``num_samples``.

        The one refit schedule of every backend: the first sample, then every
        ``refit_every``-th.
        """
        return num_samples > 0 and (num_samples - 1) % self.refit_every == 0


@dataclass(frozen=True)
class MapPrediction:
    """Posterior of ``f`` over the candidates after a sample.

    Args:
        mean: `c` Tensor of posterior means (raw units).
        variance: `c` Tensor of latent posterior variances (raw units^2).
    """

    mean: Tensor
    variance: Tensor


class BackendOptionError(LocatedError):
    """A backend option that makes no sense for a run's workspace, refused before any sample.

    Located at the option's key under ``model.backend`` (``str(err)`` is
    ``inducing: what is wrong``); a config checks it on the run's own candidates.

    Args:
        option: The option's name (its key under ``model.backend``).
        message: What is wrong, in the user's terms.
        value: The option's value.
    """

    def __init__(self, option: str, message: str, value: Any = MISSING) -> None:
        super().__init__((option,), message, value)
        self.option = option


#: The largest magnitude of a measurement a map takes: a map sums the squares of its
#: values (their spread), which must stay finite in float64 over any mission.
MAX_MEASUREMENT = 1e100


def refuse_kernel(backend: type[FieldMap], kernel: MapKernel) -> None:
    """Refuse a kernel ``backend`` cannot take, naming the key that sets it.

    Raises:
        ValueError: ``model.kernel: ...`` with the backend's reason.
    """
    refusal = backend.kernel_refusal(kernel)
    if refusal is not None:
        raise ValueError(f"model.kernel: {refusal}")


def check_measurement(x: Tensor, y: float) -> None:
    """Refuse a measurement that no GP can take: a non-finite value or location, or a value
    beyond :data:`MAX_MEASUREMENT`.

    Raises:
        ValueError: Naming the measurement.
    """
    if not math.isfinite(y) or not all(math.isfinite(v) for v in x.tolist()):
        raise ValueError(f"measurement {y!r} at {x.tolist()} is not finite")
    if abs(y) > MAX_MEASUREMENT:
        raise ValueError(f"measurement {y!r} at {x.tolist()} is beyond +-{MAX_MEASUREMENT:g}")


class FieldMap(ABC):
    """A GP map of the field over fixed candidates, updated one measurement at a time.

    A map backend (see :data:`~adaptsamp.models.MAP_BACKENDS`) is a factory
    ``(bounds=, candidates=, settings=, **options) -> FieldMap``: the fast
    path :class:`~adaptsamp.models.GPMap`, the plain BoTorch loop, or one of
    a plugin's. The engine only uses the methods below, so every backend and
    the benchmark's reference loops share everything else about a run.
    """

    @classmethod
    def kernel_refusal(cls, kernel: MapKernel) -> str | None:
        """Why this backend cannot build its map with ``kernel``, or None if it can.

        Every backend takes every kernel unless it says otherwise here (the config
        checks it at ``model.kernel`` before any run).
        """
        return None

    @property
    @abstractmethod
    def num_samples(self) -> int:
        """All measurements taken so far."""

    @abstractmethod
    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``.

        Raises:
            ValueError: If ``y`` or ``x`` is not finite.
        """

    def add_at(self, x: Tensor, y: float, time: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``, taken ``time`` seconds into the run.

        A map of space alone ignores the time (this is :meth:`add`); a map over
        space and time (the ``spatiotemporal`` backend) stamps the measurement
        with it and predicts at the latest time it was given.

        Raises:
            ValueError: If ``y`` or ``x`` is not finite (or, for a map over time, ``time``).
        """
        self.add(x, y)

    @abstractmethod
    def refit(self) -> bool:
        """Re-learn hyperparameters as scheduled; False if the fit failed (old ones kept)."""

    @abstractmethod
    def predict(self) -> MapPrediction:
        """Posterior mean and variance of ``f`` over the candidates."""

    @abstractmethod
    def model(self) -> Model:
        """The current posterior as a BoTorch model, for acquisition functions."""

    @abstractmethod
    def hyperparameters(self) -> Hyperparameters:
        """The current hyperparameters in the field's units (metres, raw units^2)."""

    def source_estimate(self) -> Tensor | None:
        """Where the map's prior mean puts the field's source (`d` Tensor, metres), or None
        if it has no source (every backend's default; a mean function such as
        ``path_loss`` has one). The run's table gives it per sample (``source_estimate_x``,
        ``source_estimate_y``)."""
        return None
