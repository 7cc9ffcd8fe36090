"""A new information function as a BoTorch acquisition, registered as a variant.

``mu + kappa * sigma`` (a UCB with a fixed kappa, on the posterior *std*) is
added to the variant registry; its option ``kappa`` comes from its signature,
so the config can set it (``{name: MeanPlusStd, kappa: 2}``) and ``adaptsamp
schema`` documents it. It is compared with the built-in MaxVar on one short
random-walk-first run.
"""

import torch
from botorch.acquisition.analytic import AnalyticAcquisitionFunction
from botorch.utils.transforms import t_batch_mode_transform
from torch import Tensor

from adaptsamp.acquisition import VARIANTS, Decision, Variant
from adaptsamp.options import Positive
from adaptsamp.study import execute, expand, parse_study


class MeanPlusStd(AnalyticAcquisitionFunction):
    """``mu(x) + kappa * sigma(x)`` on a single-output model."""

    def __init__(self, model, kappa: float) -> None:
        super().__init__(model=model)
        self.register_buffer("kappa", torch.as_tensor(kappa, dtype=torch.float64))

    @t_batch_mode_transform(expected_q=1)
    def forward(self, X: Tensor) -> Tensor:
        mean, sigma = self._mean_and_sigma(X)  # each `b x 1` (one output)
        return (mean + self.kappa * sigma).squeeze(-1)


class MeanPlusStdVariant(Variant):
    """The variant: builds the acquisition from the current map at each decision."""

    def __init__(self, kappa: Positive = 3.0) -> None:
        self.kappa = kappa

    def acquisition(self, decision: Decision) -> MeanPlusStd:
        return MeanPlusStd(decision.model, self.kappa)


if "MeanPlusStd" not in VARIANTS:
    VARIANTS.add("MeanPlusStd", MeanPlusStdVariant)

study = parse_study(
    {
        "name": "custom",
        "seed": 3,
        "scenarios": {"RW": {"team": {"battery_s": 100.0}}},
        "sweep": {
            "scenarios": ["RW"],
            "variants": [{"name": "MeanPlusStd", "kappa": 2.0}, "MaxVar"],
            "sources": [[4, 7]],
        },
    }
)
for spec in expand(study):
    final = execute(spec).iloc[-1]
    print(
        f"{spec.variant.title:>22}: {int(final['sample'])} samples, RMSE {final.rmse:.3f}, "
        f"variance {final.variance:.3f}, distance {final.distance:.1f} m"
    )
