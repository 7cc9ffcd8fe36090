"""The option types: strict numbers, and the bounds on counts and seeds that make a config
asking for an absurd number of samples fail when it is read, not when it runs."""

from __future__ import annotations

from pathlib import Path

import annotated_types
import pytest
from pydantic import TypeAdapter, ValidationError

from adaptsamp.acquisition import VARIANTS
from adaptsamp.cli import main
from adaptsamp.fields import FIELDS
from adaptsamp.models import MAP_BACKENDS
from adaptsamp.options import MAX_COUNT, Count, Seed
from adaptsamp.partition import PARTITIONS
from adaptsamp.registry import BUILTIN, Registry
from adaptsamp.robots import COST_MODELS, MOTION_MODELS
from adaptsamp.scenarios import OPENINGS

QUICK = Path(__file__).resolve().parents[1] / "configs" / "quick.yaml"
#: Every registry a config names components from.
REGISTRIES: list[Registry] = [
    VARIANTS, OPENINGS, PARTITIONS, FIELDS, MAP_BACKENDS, COST_MODELS, MOTION_MODELS,
]  # fmt: skip
#: Whole-number options left without an upper bound, and why that is safe.
UNBOUNDED = {
    # Caps (a larger one changes nothing) or schedules (0 or more: never).
    ("map_backend", "fast", "max_iterations"),
    ("map_backend", "fast", "cold_start_every"),
    ("map_backend", "fast", "cold_start_first"),
    ("map_backend", "sparse", "cold_start_every"),
    ("map_backend", "sparse", "subset"),
    ("map_backend", "auto", "subset"),
    ("map_backend", "auto", "threshold"),
    # Checked against the candidates when the config is validated.
    ("map_backend", "sparse", "inducing"),
    ("map_backend", "auto", "inducing"),
    # rows x cols checked against MAX_SWEEP_POINTS.
    ("opening", "sweep", "rows"),
    ("opening", "sweep", "cols"),
    # A window of the DEM, checked against its size.
    ("field", "dem", "row"),
    ("field", "dem", "col"),
    ("field", "dem", "rows"),
    ("field", "dem", "cols"),
}


@pytest.mark.parametrize("value", [1, 128, MAX_COUNT])
def test_a_count_takes_whole_numbers_up_to_the_bound(value):
    assert TypeAdapter(Count).validate_python(value) == value


@pytest.mark.parametrize("value", [0, -1, MAX_COUNT + 1, 10**11, 10**400, 2.0, True, "3"])
def test_a_count_refuses_the_rest(value):
    with pytest.raises(ValidationError):
        TypeAdapter(Count).validate_python(value)


def test_a_seed_is_what_torch_takes():
    seed = TypeAdapter(Seed)
    assert seed.validate_python(0) == 0 and seed.validate_python(2**64 - 1) == 2**64 - 1
    for bad in (-1, 2**64, 10**30, 1.0, True):
        with pytest.raises(ValidationError):
            seed.validate_python(bad)


def _unbounded_whole_numbers() -> set[tuple[str, str, str]]:
    found = set()
    for registry in REGISTRIES:
        for entry in registry.entries():
            if not (entry.plugin or entry.source == BUILTIN):
                continue  # registered by another test of this session
            for key, info in entry.options.model_fields.items():
                upper = any(isinstance(m, (annotated_types.Le, annotated_types.Lt))
                            for m in info.metadata)  # fmt: skip
                if info.annotation is int and not upper:
                    found.add((registry.kind, entry.name, key))
    return found


def test_every_count_option_is_bounded():
    # A new whole-number option is a Count (or a Seed) unless it is one of these.
    found = _unbounded_whole_numbers()
    assert ("opening", "sweep", "rows") in found  # the walk sees the options it checks
    assert found <= UNBOUNDED


@pytest.mark.parametrize(
    "override, key",
    [
        ("sweep.variants=[{name: MaxValueEntropy, num_y_samples: 100000000000}]",
         "sweep.variants[0].num_y_samples"),
        ("sweep.variants=[{name: MaxValueEntropy, num_mv_samples: 100001}]",
         "sweep.variants[0].num_mv_samples"),
        ("sweep.variants=[{name: MaxValueEntropy, num_fantasies: 100000000000}]",
         "sweep.variants[0].num_fantasies"),
        ("sweep.variants=[{name: MaxValueEntropy, seed: 18446744073709551616}]",
         "sweep.variants[0].seed"),
        ("scenarios.RW.opening={samples: 100000000000}", "scenarios.RW.opening.samples"),
    ],
)  # fmt: skip
def test_validate_refuses_a_huge_count_at_its_key(override, key, capsys):
    assert main(["validate", str(QUICK), "--set", override]) == 2
    err = capsys.readouterr().err
    assert f"{key}: must be " in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
