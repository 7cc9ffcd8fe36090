"""The interface of a run's map: what the engine asks of any GP implementation."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from botorch.models.model import Model
from torch import Tensor

from adaptsamp.models.priors import Hyperparameters


@dataclass(frozen=True)
class MapPrediction:
    """Posterior of ``f`` over the candidates after a sample.

    Args:
        mean: `c` Tensor of posterior means (raw units).
        variance: `c` Tensor of latent posterior variances (raw units^2).
    """

    mean: Tensor
    variance: Tensor


@dataclass(frozen=True)
class RawHyperparameters:
    """Hyperparameters in the field's own units, for the records.

    Args:
        lengthscale: RBF lengthscale in metres.
        outputscale: Signal variance in raw units^2.
        noise: Noise variance in raw units^2.
    """

    lengthscale: float
    outputscale: float
    noise: float

    @classmethod
    def from_model(cls, hp: Hyperparameters, extent: float, y_var: float) -> RawHyperparameters:
        """From the GP's units: inputs over the cube side ``extent``, outcomes over ``y_var``."""
        return cls(hp.lengthscale * extent, hp.outputscale * y_var, hp.noise * y_var)

    def to_model(self, extent: float, y_var: float) -> Hyperparameters:
        """Back to the GP's units (the inverse of :meth:`from_model`)."""
        return Hyperparameters(
            self.lengthscale / extent, self.outputscale / y_var, self.noise / y_var
        )


class FieldMap(ABC):
    """A GP map of the field over fixed candidates, updated one measurement at a time.

    The engine's own is :class:`~adaptsamp.models.map.GPMap`; reference
    implementations (a plain BoTorch loop, scikit-learn) plug in here so that
    benchmarks share everything else with the engine.
    """

    @property
    @abstractmethod
    def num_samples(self) -> int:
        """All measurements taken so far."""

    @abstractmethod
    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``."""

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
    def hyperparameters(self) -> RawHyperparameters:
        """The current hyperparameters in raw units."""
