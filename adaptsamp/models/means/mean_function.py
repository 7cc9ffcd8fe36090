"""The concept of a mean function: a prior mean with parameters a BoTorch fit learns.

A :class:`MeanFunction` is what a config names under a backend's ``mean`` (for
example ``mean: path_loss``): it builds, for one fit's data, the GPyTorch
:class:`FieldMean` module a ``SingleTaskGP`` takes as its ``mean_module``, so
``fit_gpytorch_mll`` learns its parameters jointly with the kernel's and the
noise (the GP then models the residuals from it).

A ``SingleTaskGP`` hands its mean module inputs after its input transform (the
workspace's cube mapped to the unit cube) and fits outcomes after its outcome
transform (standardised, or raw), so the module is told both
(:class:`Frame`) and keeps its parameters in metres and the field's units.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from gpytorch.means import Mean
from torch import Tensor


@dataclass(frozen=True)
class Frame:
    """Where a ``SingleTaskGP``'s inputs and outcomes live, as its mean module sees them.

    Inputs in metres are ``lower + extent * x`` of the normalised ``x``; a mean in the
    field's units ``m`` is ``(m - y_mean) / y_std`` in the model's units.

    Args:
        lower: `d` Tensor, the lower corner of the normalising cube (metres).
        extent: The cube's side (metres).
        y_mean: The outcome transform's mean (0 without one).
        y_std: The outcome transform's std (1 without one).
    """

    lower: Tensor
    extent: float
    y_mean: float = 0.0
    y_std: float = 1.0


class FieldMean(Mean, ABC):  # type: ignore[misc]
    """A GPyTorch mean module in a :class:`Frame`, with its parameters in field units."""

    @abstractmethod
    def source_estimate(self) -> Tensor | None:
        """`d` Tensor: where the mean puts the field's source (metres), or None if it has
        no source."""


class MeanFunction(ABC):
    """A mean-function kind: its options are its factory's, it builds one fit's module."""

    @abstractmethod
    def module(self, train_X: Tensor, train_Y: Tensor, bounds: Tensor, frame: Frame) -> FieldMean:
        """The mean module for a fit on these data, initialised from them.

        Args:
            train_X: `n x d` Tensor of sample locations (metres).
            train_Y: `n x 1` Tensor of measurements (the field's units).
            bounds: `2 x d` Tensor of the workspace bounds (metres).
            frame: Where the model's inputs and outcomes live.
        """
