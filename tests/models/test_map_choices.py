"""The map's open modelling choices on both backends: prior mean, units, fixed hyperparameters
and the optimiser's start, each changing what it should on a small case."""

from __future__ import annotations

import math
from typing import Any

import pytest
import torch
from pydantic import ValidationError

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import ModelSettings, backend_factory
from adaptsamp.models.exact.fitting import fit_from
from adaptsamp.models.map_choices import LIBGP, ChoiceError, MapChoices
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
C = WS.candidates()
BACKENDS = ["fast", "botorch"]
#: A small cluster of measurements round (4, 7), one point measured twice.
POINTS = [(4.0, 7.0), (5.0, 7.0), (4.0, 8.0), (3.0, 6.0), (5.0, 8.0), (4.0, 7.0)]
FAR = (C - torch.tensor([4.0, 7.0], dtype=D)).norm(dim=-1) > 6


def near_level(i: int, x: float, y: float) -> float:
    """About -40 dBm, alternating by 0.3."""
    return -40.0 + 0.3 * (-1) ** i


#: Twelve points of the Wi-Fi field of a source at (4, 7), measured without noise.
FIELD = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
FIELD_POINTS = [(float(x), float(y)) for x in (1, 4, 7) for y in (2, 6, 9, 13)]


def field_values(i: int, x: float, y: float) -> float:
    return float(FIELD.evaluate_true(torch.tensor([[x, y]], dtype=D))[0])


def fed(backend: str, points=POINTS, priors: bool = True, values=near_level, **options: Any):
    """A map of ``backend`` fed ``values`` at ``points``, refitted after each."""
    settings = ModelSettings(use_priors=priors)
    factory = backend_factory(backend, **options)
    m: Any = factory(bounds=WS.bounds, candidates=C, settings=settings)
    for i, (x, y) in enumerate(points):
        m.add(torch.tensor([x, y], dtype=D), values(i, x, y))
        assert m.refit()
    return m


def test_the_libgp_preset_is_the_reference_code_bases_start():
    # log lengthscale 0.5 (m), log signal std 0.5, log noise std 0.1.
    assert LIBGP.lengthscale == pytest.approx(math.exp(0.5))
    assert LIBGP.outputscale == pytest.approx(math.exp(1.0))
    assert LIBGP.noise == pytest.approx(math.exp(0.2))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    ("fixed", "raw"),
    [
        ("libgp", LIBGP),
        ({"lengthscale": 2.0, "outputscale": 30.0, "noise": 0.5}, Hyperparameters(2.0, 30.0, 0.5)),
    ],
)
def test_fixed_hyperparameters_stay_fixed_across_refits(backend, fixed, raw):
    m = fed(backend, POINTS[:1], hyperparameters=fixed)
    first = m.hyperparameters()
    m = fed(backend, POINTS, hyperparameters=fixed)
    assert m.hyperparameters() == first  # after six refits on other data
    for got, want in zip(vars(first).values(), vars(raw).values(), strict=True):
        assert got == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_zero_raw_prior_mean_reverts_to_0_dbm_far_from_the_data(backend):
    m = fed(backend, mean="zero", units="raw", hyperparameters="libgp")
    mean = m.predict().mean
    assert mean[FAR].abs().max() < 1.0  # 0 dBm, not the data's -40
    assert mean[(torch.tensor([4.0, 7.0], dtype=D) == C).all(-1)].item() < -30.0
    # The data mean as prior mean, with the same fixed hyperparameters: -40 far away.
    data = fed(backend, mean="data", hyperparameters="libgp").predict().mean
    assert data[FAR].mean().item() == pytest.approx(-40.0, abs=0.5)


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_a_zero_prior_mean_in_standardised_units_is_zero_raw_too(backend):
    m = fed(backend, FIELD_POINTS, mean="zero", units="standardised", values=field_values)
    seen = m.choices.standardize(m.data) if backend == "fast" else None
    if seen is not None:  # centred on 0 dBm, scaled by the data's std
        _, std = m.data.standardization()
        assert seen.y_mean == 0.0 and seen.y_std == std
    data = fed(backend, FIELD_POINTS, values=field_values).predict().mean
    assert (m.predict().mean - data).abs().max() > 0.1  # another prior, another map


@pytest.mark.slow
def test_a_learned_constant_is_the_likelihood_optimum_on_both_backends():
    # Two groups, -40 dBm round (7, 11) and -60 dBm measured 20 times at (1, 2): the data
    # mean (-54) is not the constant the likelihood puts between them (two groups, two
    # values: -50 or so).
    points = [(x, y) for x in (6.0, 7.0, 8.0) for y in (10.0, 11.0, 12.0)] + [(1.0, 2.0)] * 20
    values = [-40.0 + 0.2 * (x - 7) - 0.1 * (y - 11) for x, y in points[:9]] + [-60.0] * 20

    def level(i: int, x: float, y: float) -> float:
        return values[i]

    # With libgp's short lengthscale the far field is the constant itself.
    fast, ref = (
        fed(b, points, mean="constant", hyperparameters="libgp", values=level) for b in BACKENDS
    )
    far = (C - torch.tensor([1.0, 2.0], dtype=D)).norm(dim=-1) > 6
    far &= (C - torch.tensor([7.0, 11.0], dtype=D)).norm(dim=-1) > 6
    constant = ref.mean_constant  # raw units: the fixed model is not standardised
    assert fast.predict().mean[far] == pytest.approx(constant, abs=0.05)
    assert ref.predict().mean[far] == pytest.approx(constant, abs=0.05)
    assert abs(constant - sum(values) / len(values)) > 2.0  # not the data mean
    assert ref.hyperparameters() == pytest.approx(LIBGP)  # only the constant was learned
    # Learned with the hyperparameters (standardised units): the same map on both.
    fast, ref = (fed(b, mean="constant") for b in BACKENDS)
    assert (fast.predict().mean - ref.predict().mean).abs().max() < 1e-3
    assert ref.mean_constant != 0.0


@pytest.mark.slow
@pytest.mark.parametrize("mean", ["data", "constant", "zero"])
def test_raw_units_give_the_same_map_on_both_backends_at_the_same_hyperparameters(mean):
    ref = fed("botorch", FIELD_POINTS, mean=mean, units="raw", values=field_values)
    fast = fed("fast", FIELD_POINTS, mean=mean, units="raw", values=field_values)
    # Raw units: the GP's outcomes are the measurements themselves on both.
    assert fast.standardized().y_std == 1.0 and ref.choices.y_std(ref.model()) == 1.0
    assert fast.hyperparameters() == fast.hp.to_field_units(fast.extent, 1.0)
    # At BoTorch's optimum (a learned constant at its optimum too) the maps are one.
    fast.hp = ref.hp
    fast._state = None
    assert (fast.predict().mean - ref.predict().mean).abs().max() < 1e-4
    assert (fast.predict().variance - ref.predict().variance).abs().max() < 1e-4


def test_the_fast_backend_starts_its_first_fit_where_start_says():
    m = backend_factory("fast", start="libgp")(bounds=WS.bounds, candidates=C)
    for x, y in POINTS[:3]:
        m.add(torch.tensor([x, y], dtype=D), -40.0 + x - 2 * y)
    assert m.refit()
    data = m.standardized()
    start = MapChoices(start="libgp").initial(m.extent, data.y_std)
    assert start == LIBGP.to_model_units(m.extent, data.y_std**2)
    assert m.hp == fit_from(start, data, m.fit_options).hp
    assert m.hp != fit_from(Hyperparameters.initial(), data, m.fit_options).hp


def test_the_botorch_backend_starts_its_fit_where_start_says():
    m = backend_factory("botorch", start="libgp", units="raw")(bounds=WS.bounds, candidates=C)
    for x, y in POINTS:
        m.add(torch.tensor([x, y], dtype=D), -40.0)
    built = m._build()  # the model fit_gpytorch_mll starts from
    assert m.choices.y_std(built) == 1.0 and getattr(built, "outcome_transform", None) is None
    got = Hyperparameters(
        float(built.covar_module.base_kernel.lengthscale.detach()),
        float(built.covar_module.outputscale.detach()),
        float(built.likelihood.noise.detach()),
    )
    assert got.to_field_units(m.extent, 1.0) == pytest.approx(LIBGP)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_start_with_fixed_hyperparameters_is_refused(backend):
    with pytest.raises(ChoiceError, match="start: has no effect") as err:
        backend_factory(backend, hyperparameters="libgp", start="libgp")(
            bounds=WS.bounds, candidates=C
        )
    assert err.value.option == "start"


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"mean": "median"}, ("mean",)),
        ({"units": "dBm"}, ("units",)),
        ({"start": "random"}, ("start",)),
        ({"hyperparameters": "fixed"}, ("hyperparameters",)),
        ({"hyperparameters": 1.0}, ("hyperparameters",)),
        ({"hyperparameters": {"lengthscale": 1.0}}, ("hyperparameters", "outputscale")),
        (
            {"hyperparameters": {"lengthscale": -1.0, "outputscale": 1.0, "noise": 1.0}},
            ("hyperparameters", "lengthscale"),
        ),
        (
            {"hyperparameters": {"lengthscale": 1.0, "outputscale": math.inf, "noise": 1.0}},
            ("hyperparameters", "outputscale"),
        ),
        (
            {"hyperparameters": {"lengthscale": 1, "outputscale": 1, "noise": 1, "mean": 0}},
            ("hyperparameters", "mean"),
        ),
    ],
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_bad_choices_fail_at_their_key(backend, options, key):
    with pytest.raises(ValidationError) as err:
        backend_factory(backend, **options)
    # A lengthscale is one value or one per axis: pydantic's location then ends in the
    # union's branch (which the config's messages drop).
    assert err.value.errors()[0]["loc"][: len(key)] == key
