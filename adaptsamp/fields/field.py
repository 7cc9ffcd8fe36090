"""The base class of a sampled physical process (modelled on BoTorch's BaseTestProblem)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import torch
from torch import Tensor

from adaptsamp.located import LocatedError


class Field(torch.nn.Module, ABC):
    """A scalar process over the workspace: noise-free truth plus measurement noise.

    Subclasses implement :meth:`evaluate_true`; :meth:`forward` adds Gaussian
    noise drawn from an explicit ``torch.Generator``, so a run's noise stream
    is fixed by its seed and independent of any global RNG.

    A field's options are the keyword parameters of its ``__init__`` after
    ``bounds``. A parameter ``source: Point`` is what the sweep sets: each of
    ``sweep.sources`` is given to it in turn (a default lets the field run
    without them). A field whose sources are options of its own declares no
    ``source``; it runs once per trial, and ``sweep.sources`` is refused for it.
    :attr:`sources` lists the points to localise either way.

    Args:
        bounds: `2 x d` Tensor of the workspace bounds.
        noise_variance: Variance of the additive Gaussian measurement noise.

    Attributes:
        unit: The unit of the field's values (``"dBm"``, ``"g/m³"``): every field
            declares it, as a class attribute or, where its options change it, on
            the instance (``""`` declares a quantity without a unit). The report
            labels the RMSE, variances and colour bars of the field's runs with
            it (the variance in its square) and refuses to compare studies whose
            units differ. :class:`adaptsamp.testing.FieldTestCase` checks that it
            is declared.
        moving: Whether the field changes with time (a source that drifts): a run
            then measures, and scores its map against, :meth:`at` the time of each
            measurement. False for a field that stays as it is.
    """

    bounds: Tensor
    unit: str = ""
    moving: bool = False

    def __init__(self, bounds: Tensor, noise_variance: float) -> None:
        super().__init__()
        if noise_variance < 0:
            raise ValueError(f"noise_variance must be >= 0, got {noise_variance}")
        self.register_buffer("bounds", bounds.to(torch.float64))
        self.noise_variance = float(noise_variance)

    @property
    def dim(self) -> int:
        """Input dimension ``d``."""
        return int(self.bounds.shape[-1])

    @abstractmethod
    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free values.

        Args:
            X: `batch_shape x d` Tensor of locations.

        Returns:
            `batch_shape` Tensor of values.
        """

    def forward(self, X: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Noisy measurements at ``X`` (`batch_shape x d`), shape `batch_shape`."""
        f = self.evaluate_true(X)
        if self.noise_variance == 0:
            return f
        noise = torch.randn(f.shape, generator=generator, dtype=f.dtype)
        return f + self.noise_variance**0.5 * noise

    @property
    def sources(self) -> Tensor:
        """`k x d` Tensor of the source positions to localise (empty if none)."""
        return torch.empty(0, self.dim, dtype=torch.float64)

    def at(self, time_s: float) -> Field:
        """The field as it is ``time_s`` seconds into a run (a static field: itself).

        A :attr:`moving` field returns a static field of its state at that time
        (its sources where they have moved to); its own :meth:`evaluate_true`,
        :meth:`forward` and :attr:`sources` are its state at time 0.
        """
        return self


def source_points(sources: Sequence[Sequence[float]], bounds: Tensor) -> Tensor:
    """The `k x d` Tensor of a field's ``sources``, checked: finite, distinct, in ``bounds``.

    Args:
        sources: `k` points of `d` coordinates each, `k >= 1`.
        bounds: `2 x d` Tensor of the workspace bounds.

    Raises:
        LocatedError: At the option's key (``sources``, or ``sources[k]`` for the first
            bad source); a ``ValueError``.
    """
    points = torch.as_tensor(sources, dtype=torch.float64)
    d = int(bounds.shape[-1])
    if points.ndim != 2 or points.shape[0] == 0 or points.shape[1] != d:
        raise LocatedError(("sources",), f"must be a non-empty list of ({d}-d) points", sources)
    lo, hi = bounds.to(torch.float64)
    for k, p in enumerate(points):
        point = p.tolist()
        if not bool(torch.isfinite(p).all()):
            raise LocatedError(("sources", k), f"{point} is not a finite point", point)
        if not bool(((p >= lo) & (p <= hi)).all()):
            raise LocatedError(("sources", k), f"{point} is outside the workspace", point)
        for j in range(k):
            if torch.equal(points[j], p):
                raise LocatedError(("sources", k), f"{point} repeats sources[{j}]", point)
    return points
