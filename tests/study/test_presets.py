"""The shipped presets expand to the study of docs/method.md §8, with common random numbers."""

from collections import defaultdict
from pathlib import Path

import pytest

from adaptsamp.acquisition import STUDY_VARIANTS, VARIANTS
from adaptsamp.fields import FIELDS
from adaptsamp.study import expand, load_study

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SOURCES = [(4.0, 7.0), (0.0, 0.0), (9.0, 0.0), (0.0, 14.0), (9.0, 14.0)]


@pytest.mark.parametrize(
    ("preset", "runs", "scenarios", "exponent"),
    [
        ("paper.yaml", 700, ["HT", "RW", "FVP", "DVP"], 3),
        ("paper_n2.yaml", 350, ["HT", "RW"], 2),
        ("quick.yaml", 28, ["HT", "RW", "FVP", "DVP"], 3),
    ],
)
def test_preset_expands_to_its_distinct_runs(preset, runs, scenarios, exponent):
    study = load_study(CONFIGS / preset)
    specs = expand(study)
    assert len(specs) == runs
    assert len({s.run_id for s in specs}) == runs
    assert study.sweep.scenarios == scenarios
    assert [v.title for v in study.sweep.variants] == STUDY_VARIANTS
    for spec in specs:
        field = FIELDS.resolve(spec.field)
        assert field["path_loss_exponent"] == exponent
        assert field["log_base"] == "e"
        assert VARIANTS.resolve(spec.variant).get("scale", "raw") == "raw"


@pytest.mark.parametrize("preset", ["paper.yaml", "paper_n2.yaml"])
def test_paper_presets_sweep_the_five_sources_and_five_trials(preset):
    study = load_study(CONFIGS / preset)
    assert [tuple(s) for s in study.sweep.sources] == SOURCES
    assert study.sweep.trials == 5
    field = FIELDS.entry(study.field.name).validate(study.field.options, partial=True)
    assert field["noise_variance"] == 0.65


def test_common_random_numbers_variants_of_a_cell_share_their_seed():
    specs = expand(load_study(CONFIGS / "paper.yaml"))
    cells = defaultdict(set)
    for spec in specs:
        cells[(spec.scenario, spec.source, spec.trial)].add((spec.variant.title, spec.seed))
    assert len(cells) == 4 * 5 * 5
    seeds = []
    for cell in cells.values():
        assert len(cell) == 7  # every variant once ...
        assert len({seed for _, seed in cell}) == 1  # ... with one seed
        seeds.append(next(iter(cell))[1])
    assert len(set(seeds)) == len(seeds)  # and every cell its own


def test_the_n2_repeat_shares_its_cells_seeds_with_the_main_study():
    paper = expand(load_study(CONFIGS / "paper.yaml"))
    seeds = {(s.scenario, s.source, s.trial): s.seed for s in paper}
    n2 = expand(load_study(CONFIGS / "paper_n2.yaml"))
    assert all(seeds[(s.scenario, s.source, s.trial)] == s.seed for s in n2)
    assert not {s.run_id for s in n2} & {s.run_id for s in paper}


def test_run_ids_are_stable_and_follow_the_seed():
    a = expand(load_study(CONFIGS / "quick.yaml"))
    b = expand(load_study(CONFIGS / "quick.yaml"))
    assert [s.run_id for s in a] == [s.run_id for s in b]
    c = expand(load_study(CONFIGS / "quick.yaml", ["seed=1"]))
    assert not {s.run_id for s in a} & {s.run_id for s in c}


@pytest.mark.parametrize("preset", ["paper.yaml", "paper_n2.yaml"])
def test_paper_presets_state_every_open_choice(preset):
    import yaml

    raw = yaml.safe_load((CONFIGS / preset).read_text())
    assert set(raw["acquisition"]) == {"scale", "threshold", "variance", "ties", "revisit"}
    assert set(raw["model"]["backend"]) == {"name", "mean", "units", "hyperparameters", "start"}
    for spec in expand(load_study(CONFIGS / preset)):
        options = VARIANTS.resolve(spec.variant)
        assert options.get("variance", "y") == "y"  # a measurement's variance (docs/method.md)
        assert (options["ties"], options["revisit"]) == ("lowest_index", True)
