"""A new acquisition in a few lines: BoTorch's log expected improvement over the best
posterior mean of the candidates, as a variant with one option, registered and run from a
config next to MaxMean.
"""

from botorch.acquisition.analytic import LogExpectedImprovement

from adaptsamp.acquisition import VARIANTS, Decision, Variant
from adaptsamp.options import NonNegative
from adaptsamp.study import execute, expand, parse_study


class ExpectedImprovement(Variant):
    """Log expected improvement over the best candidate mean plus ``margin``.

    Args:
        margin: How much better than the best mean so far a gain must be (field units).
    """

    def __init__(self, margin: NonNegative = 0.0) -> None:
        self.margin = margin

    def acquisition(self, decision: Decision) -> LogExpectedImprovement:
        best = decision.model.posterior(decision.candidates.unsqueeze(-2)).mean.max()
        return LogExpectedImprovement(decision.model, best_f=best + self.margin)


VARIANTS.add("LogEI", ExpectedImprovement)

study = parse_study(
    {
        "scenarios": {"RW": {"team": {"battery_s": 100.0}}},
        "sweep": {
            "scenarios": ["RW"],
            "variants": [{"name": "LogEI", "margin": 0.5}, "MaxMean"],
            "sources": [[4, 7]],
        },
    }
)
for spec in expand(study):
    final = execute(spec).iloc[-1]
    print(f"{spec.variant.title:>18}: RMSE {final.rmse:.2f} dBm, {final.distance:.0f} m")
