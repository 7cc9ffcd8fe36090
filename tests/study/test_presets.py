"""The shipped presets expand to the study of docs/method.md §8, with common random numbers."""

from collections import defaultdict
from pathlib import Path

import pandas as pd
import pytest
import torch

from adaptsamp.acquisition import STUDY_VARIANTS, VARIANTS
from adaptsamp.fields import FIELDS
from adaptsamp.metrics import rmse
from adaptsamp.models import AutoMap, GPMap, ModelSettings, SparseGPMap
from adaptsamp.runs import model_setup
from adaptsamp.study import build, execute, expand, load_study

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


# The large site ------------------------------------------------------------------
#: configs/large.yaml shrunk to a 30 x 30 m area and about 300 samples; the switch to
#: the sparse map comes at 100 distinct points, on 225 inducing points (about 2 m apart),
#: its hyperparameters from the collapsed bound (as large.yaml has them).
SMALL_LARGE = [
    "workspace={x: [0, 30], y: [0, 30], spacing: 1}",
    "scenarios.DVP.team.starts=[[6, 6], [24, 6], [15, 15], [6, 24], [24, 24]]",
    "scenarios.DVP.team.battery_s=750",
    "sweep.sources=[[9, 18]]",
    "sweep.variants=[MaxVar]",
    "model.backend={name: auto, threshold: 100, inducing: 225, learn: bound}",
    "model.refit_every=50",
]


def test_the_large_preset_is_a_five_robot_team_on_10201_candidates():
    study = load_study(CONFIGS / "large.yaml")
    specs = expand(study)
    assert [s.variant.title for s in specs] == ["MaxVar", "Alpha0.25", "MaxMean"]
    assert study.model.refit_every == 100 and study.model.surprise_residual == 4
    sim = build(specs[0])
    assert sim.candidates.shape[0] == 10_201 and len(sim.robots) == 5
    assert isinstance(sim.map, AutoMap) and sim.map.threshold == 500
    assert sim.map.inducing == 900 and sim.map.learn == "bound"


def _exact_rmse_on(spec, frame) -> float:
    """The exact map re-learned (at doubling sample counts) on exactly a run's samples."""
    sim = build(spec)
    exact = GPMap(sim.setup.workspace.bounds, sim.candidates, ModelSettings())
    stop = 50
    for i, (x, y, value) in enumerate(frame[["x", "y", "value"]].itertuples(index=False), 1):
        exact.add(torch.tensor([x, y], dtype=torch.float64), float(value))
        if i == stop or i == len(frame):
            exact.refit()
            stop *= 2
    return rmse(exact.predict().mean, sim.truth)


def test_a_small_large_style_run_turns_sparse_and_maps_as_well_as_the_exact_gp():
    (spec,) = expand(load_study(CONFIGS / "large.yaml", SMALL_LARGE))
    maps = []
    _, configured = model_setup(spec.model)

    def keep(**context):
        maps.append(configured(**context))
        return maps[-1]

    frame = execute(spec, keep)
    assert 250 <= len(frame) <= 400
    (auto,) = maps
    assert isinstance(auto.current, SparseGPMap) and auto.switched_at is not None
    assert 100 < auto.switched_at < len(frame)
    assert frame["fit_ok"].all() and frame["rmse"].notna().all()
    assert sorted(frame["robot"].unique()) == [0, 1, 2, 3, 4]
    # Within 3% of the exact GP re-learned on the same samples (1.2% measured).
    final = float(frame["rmse"].iloc[-1])
    assert final <= 1.03 * _exact_rmse_on(spec, frame)
    # No robot is held at one point: the sparse variance falls where it measures.
    assert frame[["x", "y"]].value_counts().max() <= 5


@pytest.mark.slow
def test_a_small_large_style_run_is_bit_for_bit_the_same_again():
    (spec,) = expand(load_study(CONFIGS / "large.yaml", SMALL_LARGE))
    pd.testing.assert_frame_equal(execute(spec), execute(spec))
