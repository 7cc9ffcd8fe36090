"""Batch UCB: UCB for a robot alone, steered away from the targets others are heading to."""

import json
import math
import unittest
from dataclasses import replace

import pytest
import torch
from adaptsamp_acquisitions import BatchUCB
from botorch.acquisition.monte_carlo import qUpperConfidenceBound

from adaptsamp.acquisition import VARIANTS
from adaptsamp.cli import main
from adaptsamp.models import ModelSettings
from adaptsamp.models.botorch_loop import BoTorchLoopMap
from adaptsamp.testing import VariantTestCase
from adaptsamp.testing.decisions import SAMPLES, WORKSPACE, sample_decision

D = torch.float64


class TestBatchUCB(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return BatchUCB(beta=2.0)


class TestFewSamples(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return VARIANTS.build({"name": "qUCB", "beta": 9.0, "samples": 16, "seed": 3})


def test_alone_it_is_ucb_up_to_its_samples():
    decision = sample_decision()
    C = decision.candidates
    posterior = decision.model.posterior(C.unsqueeze(-2))
    mu, sigma = posterior.mean.reshape(-1), posterior.variance.reshape(-1).sqrt()
    values = BatchUCB(beta=2.0, samples=1024).acquisition(decision)(C.unsqueeze(-2))
    # One set of base samples for every candidate: exactly mu + kappa sigma for one kappa.
    kappa = (values - mu) / sigma
    assert float(kappa.max() - kappa.min()) < 1e-8
    assert float(kappa[0]) == pytest.approx(math.sqrt(2.0), rel=0.01)
    ucb = VARIANTS.build({"name": "UCB", "beta": 2.0})
    assert BatchUCB(beta=2.0, samples=1024).choose(decision) == ucb.choose(decision)


def test_the_others_targets_enter_as_x_pending():
    pending = torch.tensor([[2.0, 3.0], [7.0, 12.0]], dtype=D)
    acqf = BatchUCB().acquisition(sample_decision(pending=pending))
    assert isinstance(acqf, qUpperConfidenceBound)
    assert torch.equal(acqf.X_pending, pending)
    assert BatchUCB().acquisition(sample_decision()).X_pending is None


def test_it_does_not_go_where_another_robot_is_going():
    decision = sample_decision()
    C = decision.candidates
    alone = BatchUCB(beta=25.0).choose(decision)
    taken = sample_decision(pending=C[alone].unsqueeze(0))
    acqf = BatchUCB(beta=25.0).acquisition(taken)
    values = acqf(C.unsqueeze(-2))
    # Next to the pending target a candidate adds least to the batch: its value
    # falls more there, relative to UCB alone, than far away.
    single = BatchUCB(beta=25.0).acquisition(decision)(C.unsqueeze(-2))
    near = (C - C[alone]).norm(dim=-1) <= 1.0
    assert float((single - values)[near].mean()) > float((single - values)[~near].mean())
    choice = BatchUCB(beta=25.0).choose(taken)
    assert float((C[choice] - C[alone]).norm()) > 1.0


@pytest.mark.filterwarnings("ignore::linear_operator.utils.warnings.NumericalWarning")
def test_it_runs_on_the_botorch_reference_map_too():
    reference = BoTorchLoopMap(WORKSPACE.bounds, WORKSPACE.candidates(), ModelSettings())
    for x, y in SAMPLES:
        reference.add(torch.tensor(x, dtype=D), y)
    reference.refit()
    C = WORKSPACE.candidates()
    decision = replace(sample_decision(pending=C[[7, 40]]), model=reference.model())
    values = BatchUCB().acquisition(decision)(C.unsqueeze(-2))
    assert values.shape == (len(C),) and bool(torch.isfinite(values).all())
    assert BatchUCB().choose(decision) not in (7, 40)


@pytest.mark.parametrize(
    "options, key",
    [({"samples": 10**11}, "samples"), ({"samples": 0}, "samples"), ({"seed": 2**64}, "seed")],
)
def test_validate_refuses_a_count_or_seed_out_of_bounds(options, key, tmp_path, capsys):
    config = tmp_path / "q.yaml"
    variant = json.dumps({"name": "qUCB", **options})
    config.write_text(f"sweep: {{scenarios: [DVP], variants: [{variant}]}}\n")
    assert main(["validate", str(config)]) == 2
    err = capsys.readouterr().err
    assert f"sweep.variants[0].{key}: must be " in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
