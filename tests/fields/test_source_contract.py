"""The contract between a field and the sweep's sources: a field's ``source`` parameter is
what each of ``sweep.sources`` sets; a field without one runs without them."""

from __future__ import annotations

import pytest
import torch
from torch import Tensor

from adaptsamp.fields import FIELDS, Field
from adaptsamp.options import Point, Positive
from adaptsamp.study import ConfigError, execute, expand, parse_study
from tests.conftest import small_study


class Ridge(Field):
    """A ridge along ``y = y0`` whose peak is its own option, not a swept source.

    Args:
        bounds: `2 x 2` workspace bounds.
        peak: The ridge's highest point, m.
        noise_variance: Of one measurement.
    """

    def __init__(
        self, bounds: Tensor, peak: Point = (4.0, 7.0), noise_variance: Positive = 0.1
    ) -> None:
        super().__init__(bounds, noise_variance)
        self.peak = torch.tensor(peak, dtype=torch.float64)

    def evaluate_true(self, X: Tensor) -> Tensor:
        return -((X - self.peak) ** 2).sum(dim=-1)

    @property
    def sources(self) -> Tensor:
        return self.peak.unsqueeze(0)


@pytest.fixture
def ridge():
    FIELDS.add("test_ridge", Ridge)
    yield
    FIELDS.remove("test_ridge")


def test_a_field_without_a_source_parameter_runs_without_sweep_sources(ridge):
    cfg = small_study(["RW"], ["MaxVar"], battery=20.0, field={"name": "test_ridge"})
    del cfg["sweep"]["sources"]
    (spec,) = expand(parse_study(cfg))
    assert spec.source is None and spec.field.name == "test_ridge"
    frame = execute(spec)
    assert len(frame) > 0 and frame["rmse"].notna().all()


def test_sweep_sources_for_a_field_without_a_source_parameter_say_so_at_the_key(ridge):
    cfg = small_study(["RW"], ["MaxVar"], field={"name": "test_ridge"})
    with pytest.raises(ConfigError) as err:
        parse_study(cfg)
    assert err.value.messages == [
        "sweep.sources: the test_ridge field takes no source parameter, so the sweep "
        "cannot set one: leave sweep.sources out (the field's own options say where its "
        "sources are)"
    ]


def test_a_field_that_needs_a_source_and_has_none_is_told_so():
    cfg = small_study(["RW"], ["MaxVar"])
    del cfg["sweep"]["sources"]
    with pytest.raises(ConfigError) as err:
        expand(parse_study(cfg))  # a session's config needs none: its world has the values
    assert err.value.messages == [
        "field.source: the wifi field needs a source; set sweep.sources or field.source"
    ]
