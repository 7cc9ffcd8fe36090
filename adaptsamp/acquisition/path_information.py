"""The information a path's measurements would bring: how planners compare paths.

A one-step variant scores single candidates with a BoTorch acquisition function;
a planner that looks further compares whole paths, each a sequence of the points
its robot would measure at. A :class:`PathInformation` scores a batch of such
sequences against the current map. Every variant gives one
(:meth:`adaptsamp.acquisition.Variant.path_information`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from torch import Tensor


class PathInformation(ABC):
    """What the measurements along candidate paths would bring to the current map."""

    @abstractmethod
    def __call__(self, points: Tensor) -> Tensor:
        """The information of each path's measurements.

        Args:
            points: `b x m x d` Tensor: ``b`` paths, each the ``m`` points (``m >= 1``)
                its robot would measure at, in order.

        Returns:
            `b` Tensor; larger is better. Comparable across calls with the same ``m``
            on one map; an implementation whose values are additive in the
            measurements (as an integrated variance reduction is) is comparable across
            ``m`` too.
        """


class PathAcquisition(ABC):
    """An acquisition function that also scores whole paths exactly, in one batch.

    A variant whose acquisition is one of these plans with
    :meth:`path_information` (otherwise with the sequential scoring of
    :class:`~adaptsamp.acquisition.sequential_information.SequentialInformation`).
    """

    @abstractmethod
    def path_information(self) -> PathInformation:
        """The information of paths on the map this acquisition was built on."""
