"""The GP map of a survey: every measurement into the project's map, hyperparameters learned."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pandas as pd
import torch
from torch import Tensor

from adaptsamp.engine.threads import one_thread
from adaptsamp.models import FieldMap, GPMap, Hyperparameters, ModelSettings
from adaptsamp.options import PositiveInt
from adaptsamp.recorded.binning import Binned, bin_positions
from adaptsamp.recorded.recording import validated
from adaptsamp.recorded.survey import Survey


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
        binned: How the positions were fit on (see :mod:`adaptsamp.recorded.binning`).
    """

    survey: Survey
    candidates: Tensor
    mean: Tensor
    variance: Tensor
    hyperparameters: Hyperparameters
    fit_ok: bool
    binned: Binned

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
            "positions": {
                "distinct": self.binned.distinct,
                "fitted": self.binned.locations,
                "binned_cell_m": self.binned.cell,
            },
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


@validated
def map_survey(
    survey: Survey, /, max_points: PositiveInt = 1000, fit: ModelSettings | None = None
) -> RecordedMap:
    """Map ``survey`` with :class:`~adaptsamp.models.GPMap`, learning its hyperparameters.

    Replicated positions collapse exactly; beyond ``max_points`` distinct
    positions they are binned (:func:`~adaptsamp.recorded.binning.bin_positions`)
    so that the exact fit stays within seconds.

    Args:
        survey: The measurements.
        max_points: Most distinct positions the GP is fit on exactly.
        fit: How hyperparameters are learned: priors and refit schedule (the
            engine's defaults if None).
    """
    ws = survey.workspace
    candidates = ws.candidates()
    binned = bin_positions(survey.points.numpy(), ws.bounds[0].numpy(), max_points)
    with one_thread():
        fmap = GPMap(ws.bounds, candidates, fit or ModelSettings())
        feed(fmap, torch.from_numpy(binned.points), survey.values)
        fit_ok = fmap.refit()
        prediction = fmap.predict()
    return RecordedMap(
        survey=survey,
        candidates=candidates,
        mean=prediction.mean,
        variance=prediction.variance,
        hyperparameters=fmap.hyperparameters(),
        fit_ok=fit_ok,
        binned=binned,
    )
