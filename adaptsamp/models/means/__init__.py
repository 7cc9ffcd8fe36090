"""The map's mean functions: prior means with parameters learned with the GP's.

A backend's ``mean`` option takes ``data``, ``constant`` or ``zero`` (the open
modelling choices of :mod:`adaptsamp.models.map_choices`), or a name of
:data:`MEANS` (``mean: path_loss``, or ``mean: {name: path_loss, log_base:
"10"}``): a :class:`MeanFunction` whose parameters ``fit_gpytorch_mll`` learns
jointly with the hyperparameters, the GP modelling the residuals. The botorch
backend takes them. Plugins add mean functions (:class:`MeanFunction`
subclasses) under the entry-point group ``adaptsamp.means``.

mean_function (the concept) -> path_loss (the log-distance law).
"""

from adaptsamp.models.means.mean_function import FieldMean, Frame, MeanFunction
from adaptsamp.models.means.path_loss import PathLoss, PathLossMean
from adaptsamp.registry import Registry

#: The map's mean functions by name, each a :class:`MeanFunction` factory.
MEANS: Registry[MeanFunction] = Registry("mean", base=MeanFunction)
MEANS.add(
    "path_loss",
    PathLoss,
    description="log-distance path loss P0 - 10 n log(|x - s| / d0), s, P0 and n learned",
)

__all__ = ["MEANS", "FieldMean", "Frame", "MeanFunction", "PathLoss", "PathLossMean"]
