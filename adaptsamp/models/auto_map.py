"""The ``auto`` map backend: exact while the data are few, sparse once they are many."""

from __future__ import annotations

from botorch.models.model import Model
from torch import Tensor

from adaptsamp.models.exact.exact_map import GPMap
from adaptsamp.models.interface import FieldMap, MapPrediction, ModelSettings, refuse_kernel
from adaptsamp.models.kernels import MapKernel
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.sparse.sparse_map import (
    LEARN,
    MAX_INDUCING,
    SUBSET,
    Learning,
    SparseGPMap,
    check_lattice_options,
    product_kernels_only,
)
from adaptsamp.options import Count


class AutoMap(FieldMap):
    """The fast exact map until the distinct points pass ``threshold``, then the sparse one.

    An exact fit costs O(m^3) in the ``m`` distinct points and its posterior
    O(c m^2) after each fit; the sparse map's, on a lattice of ``M`` inducing
    points, O(M^3 + M^2 u_y) (``u_y`` distinct sampled ``y``) and O(M^2) a sample.
    Below the threshold this map *is* the fast backend at its defaults (same
    numbers bit for bit); at the sample that brings the ``threshold + 1``-th
    distinct point it hands its data, hyperparameters and fit history to a
    :class:`~adaptsamp.models.sparse.sparse_map.SparseGPMap`, which goes on from there.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares.
        threshold: Distinct sample points up to which the map stays exact.
        inducing: The sparse map's inducing points (see ``sparse``); None (the
            default): two per lengthscale along each axis, following the fits.
        max_inducing: The most inducing points of a lattice that follows the
            lengthscale (see ``sparse``).
        learn: How the sparse map learns its hyperparameters (see ``sparse``;
            ``bound`` by default).
        subset: The most distinct points the sparse map's hyperparameter fits
            see (``learn: subset``).

    Raises:
        BackendOptionError: If ``inducing`` makes no sense for the candidates
            (checked at once, not when the switch comes).
        ValueError: If ``settings.kernel`` is not a product over axes (the sparse map's
            lattice needs one; checked at once too).
    """

    @classmethod
    def kernel_refusal(cls, kernel: MapKernel) -> str | None:
        """Kernels the sparse map it turns into cannot take (not products over axes)."""
        return product_kernels_only("auto", kernel)

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
        *,
        threshold: Count = 1000,
        inducing: Count | None = None,
        max_inducing: Count = MAX_INDUCING,
        learn: Learning = LEARN,
        subset: Count = SUBSET,
    ) -> None:
        check_lattice_options(inducing, max_inducing, candidates.shape[0])
        refuse_kernel(type(self), settings.map_kernel)
        self.bounds, self.candidates, self.settings = bounds, candidates, settings
        self.threshold, self.inducing, self.subset = threshold, inducing, subset
        self.learn, self.max_inducing = learn, max_inducing
        self.current: GPMap | SparseGPMap = GPMap(bounds, candidates, settings)
        #: The sample at which the map turned sparse (None while it is exact).
        self.switched_at: int | None = None

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return self.current.num_samples

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement; switch to the sparse map once the points are too many."""
        self.current.add(x, y)
        exact = self.current
        if isinstance(exact, GPMap) and exact.data.num_distinct > self.threshold:
            self.current = SparseGPMap.adopt(
                exact.data,
                exact.hp,
                exact.fits,
                self.bounds,
                self.candidates,
                self.settings,
                self.inducing,
                self.subset,
                self.learn,
                self.max_inducing,
            )
            self.switched_at = self.num_samples

    def refit(self) -> bool:
        """Re-learn as the current map's schedule says."""
        return self.current.refit()

    def predict(self) -> MapPrediction:
        """Posterior mean and variance of ``f`` over the candidates."""
        return self.current.predict()

    def model(self) -> Model:
        """The current map's BoTorch model."""
        return self.current.model()

    def hyperparameters(self) -> Hyperparameters:
        """The current hyperparameters in metres and raw units."""
        return self.current.hyperparameters()
