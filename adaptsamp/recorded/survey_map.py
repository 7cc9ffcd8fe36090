"""The GP map of a survey: every measurement into the map a ``model:`` section describes.

Recorded data go the road a run's map goes (:func:`adaptsamp.runs.map_for`): whatever
``model:`` says, or by default :func:`recorded_model`, the ``auto`` backend learning by
the sparse bound, which is the exact map while the distinct positions are few and a
sparse map on a lattice of inducing points beyond (``benchmarks/bench_recorded.py``
measures it against the exact map on every measurement).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pandas as pd
from pydantic import ValidationError
from torch import Tensor

from adaptsamp.config.errors import from_validation_error
from adaptsamp.config.schema import ModelConfig
from adaptsamp.engine.threads import one_thread
from adaptsamp.models import FieldMap, Hyperparameters
from adaptsamp.recorded.survey import Survey
from adaptsamp.runs import map_for
from adaptsamp.workspace import Workspace

#: The inducing points of the recorded data's default map (fewer where the workspace has
#: fewer candidates): the lattice its figures were measured on, fixed.
RECORDED_INDUCING = 400


@dataclass(frozen=True)
class RecordedMap:
    """The posterior of the field on a survey's candidates.

    Args:
        survey: The measurements mapped.
        candidates: `c x 2` Tensor of candidate points.
        mean: `c` Tensor, posterior mean of the field.
        variance: `c` Tensor, posterior variance of the field (no noise).
        hyperparameters: Learned, in metres and the values' units.
        fit_ok: False if the fit failed (the initial hyperparameters were kept).
        backend: The map backend that fit it (``auto``'s: the one it ended as).
        distinct: The distinct measured positions.
    """

    survey: Survey
    candidates: Tensor
    mean: Tensor
    variance: Tensor
    hyperparameters: Hyperparameters
    fit_ok: bool
    backend: str
    distinct: int

    def frame(self) -> pd.DataFrame:
        """One row per candidate: ``x, y, mean, variance``."""
        return pd.DataFrame(
            {
                "x": self.candidates[:, 0].numpy(),
                "y": self.candidates[:, 1].numpy(),
                "mean": self.mean.numpy(),
                "variance": self.variance.numpy(),
            }
        )

    def summary(self) -> dict[str, Any]:
        """The data summary, the fitted positions and the hyperparameters."""
        hp = self.hyperparameters
        return {
            **self.survey.summary(),
            "positions": {"distinct": self.distinct},
            "backend": self.backend,
            "hyperparameters": {
                "lengthscale_m": hp.lengthscale,
                "outputscale": hp.outputscale,
                "noise": hp.noise,
                "fit_ok": self.fit_ok,
            },
        }


def feed(fmap: FieldMap, points: Tensor, values: Tensor) -> None:
    """Add every measurement (`n x 2` ``points``, `n` ``values``) to ``fmap``, in order."""
    for point, value in zip(points, values.tolist(), strict=True):
        fmap.add(point, value)


def recorded_model(workspace: Workspace) -> ModelConfig:
    """The map recorded data get when no ``model:`` is given.

    The ``auto`` backend: exact up to 1,000 distinct positions (the fast backend, as a
    run's map), then sparse, learning by its collapsed bound (``learn: bound``), with
    at most as many inducing points as the workspace has candidates less one. On 3,000
    noisy Wi-Fi measurements its error against the field is within 0.1% of the exact
    map's on every measurement, or 2.5% below it; learning on a subset of the points
    instead was up to 19% above it, and binning the positions into 1,000 cells 0.9% to
    2.5% above (``benchmarks/bench_recorded.py``).
    """
    candidates = workspace.candidates().shape[0]
    inducing = max(1, min(RECORDED_INDUCING, candidates - 1))
    return ModelConfig(backend={"name": "auto", "learn": "bound", "inducing": inducing})


def model_config(model: ModelConfig | Mapping[str, Any]) -> ModelConfig:
    """``model`` as a :class:`ModelConfig` (a mapping is read as a config's ``model:``).

    Raises:
        ConfigError: One line per problem, each at its key under ``model``.
    """
    if isinstance(model, ModelConfig):
        return model
    try:
        return ModelConfig.model_validate(dict(model))
    except ValidationError as err:
        raise from_validation_error(err, prefix="model", data=dict(model)) from None


def map_survey(
    survey: Survey, /, model: ModelConfig | Mapping[str, Any] | None = None
) -> RecordedMap:
    """Map ``survey`` with the map ``model`` describes, learning its hyperparameters.

    Args:
        survey: The measurements.
        model: A config's ``model:`` section (a :class:`ModelConfig` or its mapping);
            default: :func:`recorded_model`.

    Raises:
        ConfigError: If ``model`` is not a valid ``model:`` section, or its backend
            refuses its options for this workspace (the key named).
    """
    ws = survey.workspace
    config = recorded_model(ws) if model is None else model_config(model)
    with one_thread():
        fmap = map_for(config, ws)
        feed(fmap, survey.points, survey.values)
        fit_ok = fmap.refit()
        prediction = fmap.predict()
    return RecordedMap(
        survey=survey,
        candidates=ws.candidates(),
        mean=prediction.mean,
        variance=prediction.variance,
        hyperparameters=fmap.hyperparameters(),
        fit_ok=fit_ok,
        backend=_backend_name(fmap),
        distinct=int(survey.points.unique(dim=0).shape[0]),
    )


def _backend_name(fmap: FieldMap) -> str:
    """The registered name of the backend that holds the map now (``auto``'s current one)."""
    from adaptsamp.models import MAP_BACKENDS

    current = getattr(fmap, "current", fmap)
    for name in MAP_BACKENDS.names():
        if type(current) is MAP_BACKENDS.entry(name).factory:
            return name
    return type(current).__name__
