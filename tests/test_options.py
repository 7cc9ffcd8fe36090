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


def _whole_numbers() -> dict[tuple[str, str, str], bool]:
    """Every whole-number option of a built-in or plugin component: whether it has an
    upper bound."""
    found = {}
    for registry in REGISTRIES:
        for entry in registry.entries():
            if not (entry.plugin or entry.source == BUILTIN):
                continue  # registered by another test of this session
            for key, info in entry.options.model_fields.items():
                upper = any(isinstance(m, (annotated_types.Le, annotated_types.Lt))
                            for m in info.metadata)  # fmt: skip
                if info.annotation is int:
                    found[registry.kind, entry.name, key] = upper
    return found


def test_every_count_option_is_bounded():
    # Every whole-number option has an upper bound: a Count, a Seed or a range of its own
    # (a cap, a schedule, a sweep's rows and a DEM's window included).
    found = _whole_numbers()
    assert ("opening", "sweep", "rows") in found  # the walk sees the options it checks
    assert ("field", "dem", "row") in found
    assert [key for key, bounded in found.items() if not bounded] == []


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
