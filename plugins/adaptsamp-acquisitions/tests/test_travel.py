"""The travel-cost wrapper: its formula, the motion model's legs, any inner variant, options."""

import math
import unittest
from dataclasses import replace
from functools import partial

import pytest
import torch
from adaptsamp_acquisitions import TravelDiscounted, straight_lines
from botorch.acquisition.analytic import PosteriorStandardDeviation

from adaptsamp.acquisition import VARIANTS
from adaptsamp.cli import main
from adaptsamp.registry import Component
from adaptsamp.robots import MOTION_MODELS
from adaptsamp.study import expand, parse_study
from adaptsamp.testing import AcquisitionTestCase, VariantTestCase
from adaptsamp.testing.decisions import sample_decision

D = torch.float64


def build(**options):
    return VARIANTS.build({"name": "TravelCost", **options})


class TestDefault(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return build()


class TestTimeRatioOverUCB(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return build(inner={"name": "UCB", "beta": 4.0}, per_second=0.3, form="ratio")


class TestOverSwitching(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return build(inner={"name": "MaxVarMaxMean", "threshold": 40.0}, per_metre=0.5)


class TestDiscountedStdDev(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        C = sample_decision().candidates
        position = torch.tensor([4.0, 7.0], dtype=D)
        return TravelDiscounted(PosteriorStandardDeviation(model), C, straight_lines(position), 0.3)


def with_motion(decision, motion):
    """``decision`` for a robot that moves by ``motion`` (as the engine hands it over)."""
    travel = partial(MOTION_MODELS.build(motion).legs, decision.position)
    return replace(decision, travel=travel)


@pytest.mark.parametrize("form", ["exponential", "ratio"])
def test_values_are_the_documented_formula(form):
    allowed = sample_decision().candidates[:, 0] >= 3
    decision = with_motion(sample_decision(allowed), {"name": "straight_line", "speed": 0.5})
    variant = build(inner="Alpha0.25", per_metre=0.3, per_second=0.1, form=form)
    C = decision.candidates
    inner = VARIANTS.build("Alpha0.25").acquisition(decision)(C.unsqueeze(-2))
    low, high = inner[allowed].min(), inner[allowed].max()
    u = ((inner - low) / (high - low)).clamp_min(0)
    distance = (C - decision.position).norm(dim=-1)
    cost = 0.3 * distance + 0.1 * distance / 0.5
    expected = u * torch.exp(-cost) if form == "exponential" else u / (1 + cost)
    got = variant.acquisition(decision)(C.unsqueeze(-2))
    assert torch.allclose(got, expected, rtol=1e-12, atol=1e-15)
    assert bool((got[allowed] >= 0).all()) and float(got[allowed].max()) <= 1.0


@pytest.mark.parametrize(
    "inner", ["MaxMean", "Alpha0.5", "MaxVar", {"name": "UCB", "beta": 9.0}, "qUCB"]
)
def test_without_cost_it_chooses_what_its_inner_variant_chooses(inner):
    decision = sample_decision(pending=torch.tensor([[8.0, 2.0]], dtype=D))
    plain = VARIANTS.build(inner).choose(decision)
    assert build(inner=inner, per_metre=0.0).choose(decision) == plain


def test_the_dearer_the_metre_the_nearer_the_choice():
    decision = sample_decision()
    C = decision.candidates
    distances = []
    for rate in (0.0, 0.05, 0.2, 1.0, 5.0):
        choice = build(inner="MaxVar", per_metre=rate).choose(decision)
        distances.append(float((C[choice] - decision.position).norm()))
    assert distances == sorted(distances, reverse=True)
    assert distances[0] > 5 and distances[-1] <= 1.0


def test_travel_is_the_robot_s_own_legs():
    # From (4, 7): a lattice robot pays 4 m to (6, 9) and 4 m to (4, 11); a straight
    # line is shorter on the diagonal. Compare the discount on those two candidates.
    decision = sample_decision()
    C = decision.candidates
    diagonal = int(((C - torch.tensor([6.0, 9.0], dtype=D)).norm(dim=-1)).argmin())
    straight = int(((C - torch.tensor([4.0, 11.0], dtype=D)).norm(dim=-1)).argmin())
    variant = build(inner="MaxVar", per_metre=0.5)
    for motion, same in [({"name": "grid", "speed": 1.0}, True), ("straight_line", False)]:
        spec = motion if isinstance(motion, dict) else {"name": motion, "speed": 1.0}
        acqf = variant.acquisition(with_motion(decision, spec))
        lengths, _ = acqf.travel(C[[diagonal, straight]])
        assert math.isclose(lengths[0], lengths[1]) == same, lengths
        assert float(lengths[1]) == pytest.approx(4.0)


def test_an_accelerating_uav_pays_for_short_hops_in_time():
    decision = with_motion(
        sample_decision(), {"name": "trapezoidal", "speed": 3.6, "acceleration": 1.0}
    )
    acqf = build(per_metre=0.0, per_second=1.0).acquisition(decision)
    points = torch.tensor([[5.0, 7.0], [8.0, 7.0]], dtype=D)  # 1 m and 4 m away
    _, durations = acqf.travel(points)
    assert durations.tolist() == pytest.approx([2.0, 4.0])  # 2 sqrt(L / a)
    assert torch.allclose(acqf.cost(points), durations)


def test_the_inner_variant_keeps_its_run_state():
    variant = build(inner={"name": "MaxVarMaxMean", "threshold": 1e6})
    variant.acquisition(sample_decision())
    assert variant.inner.switched  # mean variance < 1e6: it has switched to MaxMean


def test_without_a_motion_model_distance_is_straight_and_time_is_refused():
    decision = replace(sample_decision(), travel=None)  # a replay of recorded data
    acqf = build(per_metre=1.0).acquisition(decision)
    lengths, _ = acqf.travel(torch.tensor([[7.0, 11.0]], dtype=D))
    assert lengths.tolist() == [5.0]
    with pytest.raises(ValueError, match="per_second needs the robot's motion model"):
        build(per_second=1.0).acquisition(decision)


def test_a_baseline_inside_is_refused():
    with pytest.raises(ValueError, match="inner: 'baseline' is not adaptive"):
        build(inner="baseline")


def study(variant, **extra):
    return {
        "sweep": {"scenarios": ["RW"], "variants": [variant], "sources": [[4, 7]]},
        **extra,
    }


def test_the_acquisition_block_reaches_the_inner_variant():
    spec = expand(parse_study(study({"name": "TravelCost", "inner": "Alpha0.25"},
                                    acquisition={"scale": "minmax"})))[0]  # fmt: skip
    assert spec.variant.options["inner"] == Component("Alpha0.25", {"scale": "minmax"})
    assert spec.variant.title == "TravelCost(inner=Alpha0.25)"
    built = VARIANTS.build(spec.variant)
    assert built.inner.scale == "minmax"


def test_a_stated_default_inner_is_the_same_run():
    implicit = expand(parse_study(study("TravelCost")))[0]
    explicit = expand(parse_study(study({"name": "TravelCost", "inner": "MaxVar"})))[0]
    other = expand(parse_study(study({"name": "TravelCost", "inner": "MaxMean"})))[0]
    assert implicit.run_id == explicit.run_id != other.run_id


PLUGIN = "(variant 'TravelCost' of plugin package 'adaptsamp-acquisitions')"


@pytest.mark.parametrize(
    ("variant", "message"),
    [
        (
            "{name: TravelCost, inner: {name: UCB, beta: -1}}",
            f"sweep.variants[0].inner.beta: must be > 0, got -1 {PLUGIN}",
        ),
        (
            "{name: TravelCost, inner: {name: TravelCost, inner: {name: UCB, beta: .nan}}}",
            f"sweep.variants[0].inner.inner.beta: must be a finite number, got .nan {PLUGIN}",
        ),
        (
            "{name: TravelCost, inner: MaxVr}",
            "sweep.variants[0].inner: unknown variant 'MaxVr'; known:",
        ),
        (
            "{name: TravelCost, inner: {beta: 2}}",
            "sweep.variants[0].inner: needs a 'name' (a variant name)",
        ),
        (
            "{name: TravelCost, per_metre: .inf}",
            f"sweep.variants[0].per_metre: must be a finite number, got .inf {PLUGIN}",
        ),
        (
            "{name: TravelCost, per_metre: -0.1}",
            "sweep.variants[0].per_metre: must be >= 0, got -0.1",
        ),
        (
            "{name: TravelCost, form: linear}",
            "sweep.variants[0].form: must be 'exponential' or 'ratio', got 'linear'",
        ),
        ("{name: TravelCost, per_km: 1}", f"sweep.variants[0].per_km: unknown key {PLUGIN}"),
        (
            "{name: TravelCost, inner: baseline}",
            "sweep.variants (TravelCost(inner=baseline)): inner: 'baseline' is not adaptive",
        ),
    ],
)
def test_bad_options_exit_2_with_one_line_naming_the_key(tmp_path, capsys, variant, message):
    config = tmp_path / "c.yaml"
    config.write_text(f"sweep: {{scenarios: [RW], variants: [{variant}], sources: [[4, 7]]}}\n")
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def survey(tmp_path):
    """A recorded survey of 30 measurements (CSV), for replay."""
    generator = torch.Generator().manual_seed(0)
    points = torch.rand(30, 2, generator=generator, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    values = -40 - 20 * torch.rand(30, generator=generator, dtype=D)
    path = tmp_path / "survey.csv"
    rows = [
        f"{x:.3f},{y:.3f},{v:.3f}"
        for (x, y), v in zip(points.tolist(), values.tolist(), strict=True)
    ]
    path.write_text("x,y,value\n" + "\n".join(rows) + "\n")
    return path


def test_a_replay_discounts_by_straight_distance(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["replay", str(survey(tmp_path)), "--variant", "TravelCost", "--quiet"]
    assert main([*args, "--option", "per_metre=0.5", "--out", str(out)]) == 0
    assert (out / "replay.parquet").is_file()
    assert "replay of" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("per_second=1", "variant TravelCost(per_second=1): per_second needs the robot's motion"),
        ("inner={name: UCB, beta: -1}", "--option inner.beta: must be > 0, got -1"),
        ("inner=baseline", "variant TravelCost(inner=baseline): inner: 'baseline' is not adaptive"),
    ],
)
def test_a_replay_that_cannot_be_done_exits_2_naming_why(tmp_path, capsys, option, message):
    out = tmp_path / "out"
    args = ["replay", str(survey(tmp_path)), "--variant", "TravelCost", "--quiet"]
    assert main([*args, "--option", option, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
