"""The sparse map: a GP on a lattice of inducing points, for many measurements.

lattice (the inducing grid's covariances as products of its axes) ->
collapsed_bound (Titsias' bound and its posterior) -> sparse_model (the BoTorch
model acquisitions read) -> sparse_map (:class:`SparseGPMap`, the ``sparse`` backend).
"""

from adaptsamp.deprecation import renamed

#: Names the module ``adaptsamp.models.sparse`` had before it became this package.
_OLD_NAMES = ("SparseData", "SparsePosterior", "at_measured_points", "inducing_grid", "log_bound")


__getattr__ = renamed(
    __name__, {name: f"adaptsamp.models.sparse.collapsed_bound.{name}" for name in _OLD_NAMES}
)
