"""The exact map: a GP on the distinct measured points, its likelihood, fits and posterior.

likelihood (closed-form marginal likelihood and gradient on replicated data) ->
quasi_newton + fitting (the hyperparameter fits) -> cholesky + incremental (the
posterior kept up to date sample by sample) -> replicated_data (the sufficient
statistics) -> replicated_model (the BoTorch model acquisitions read) ->
exact_map (:class:`GPMap`, the ``fast`` backend).
"""

from adaptsamp.deprecation import renamed

#: Names the module ``adaptsamp.models.exact`` had before it became this package.
_OLD_NAMES = (
    "MIN_VARIANCE",
    "PosteriorState",
    "Standardized",
    "log_likelihood_at",
    "log_marginal_likelihood",
    "log_posterior_density",
    "log_prior",
)


__getattr__ = renamed(
    __name__, {name: f"adaptsamp.models.exact.likelihood.{name}" for name in _OLD_NAMES}
)
