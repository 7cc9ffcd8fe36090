"""Variants from any BoTorch acquisition (options from its signature, pending points passed),
and the selection every variant shares (ties, the robot's own position)."""

import torch

from adaptsamp.acquisition import VARIANTS, Decision, Selection, acquisition_variant
from adaptsamp.acquisition.standard import UCB
from adaptsamp.testing.decisions import WORKSPACE, sample_decision

D = torch.float64


class Recording(UCB):
    """UCB noting the pending points it was given.

    Args:
        model: The map.
        candidates: The candidates.
        pending: Pending points.
        beta: Exploration weight.
        note: Where to note.
    """

    seen: list = []

    def __init__(self, model, candidates, pending=None, *, beta: float = 1.0, note: str = "a"):
        Recording.seen.append((note, None if pending is None else pending.tolist()))
        super().__init__(model, candidates, pending, beta=beta)


def test_keyword_options_of_the_class_become_the_variants_options():
    VARIANTS.add("test_rec", acquisition_variant(Recording))
    try:
        entry = VARIANTS.entry("test_rec")
        # Its own options, and the tie and revisit rules every variant takes.
        assert set(entry.options.model_fields) == {"beta", "note", "ties", "revisit"}
        assert entry.options.model_fields["note"].description == "Where to note."
        variant = VARIANTS.build({"name": "test_rec", "note": "b"})
        pending = torch.tensor([[9.0, 14.0]], dtype=D)
        Recording.seen.clear()
        variant.choose(sample_decision(pending=pending))
        variant.choose(sample_decision())
        assert Recording.seen == [("b", [[9.0, 14.0]]), ("b", None)]
    finally:
        VARIANTS.remove("test_rec")


def test_the_core_acquisitions_are_variants_with_their_options():
    ucb = VARIANTS.entry("UCB").defaults()
    assert ucb == {"beta": 2.0, "ties": "lowest_index", "revisit": True}
    assert "num_mv_samples" in VARIANTS.entry("MaxValueEntropy").options.model_fields
    assert VARIANTS.component({"name": "UCB", "beta": 4}).title == "UCB(beta=4)"
    decision = sample_decision()
    for name in ["UCB", "PosteriorStdDev", "IntegratedVariance", "MaxValueEntropy"]:
        index = VARIANTS.build(name).choose(decision)
        assert 0 <= index < len(decision.candidates), name


# The selection every variant shares: ties and the robot's own position --------------
def flat_decision(position=(4.0, 7.0), allowed=None) -> Decision:
    """A real map whose posterior mean is the same at every candidate: one measurement,
    fixed hyperparameters (its mean is the data mean everywhere, exactly)."""
    from adaptsamp.models import ModelSettings, backend_factory

    C = WORKSPACE.candidates()
    fixed = {"lengthscale": 0.5, "outputscale": 1.0, "noise": 1.0}
    m = backend_factory("fast", hyperparameters=fixed)(
        bounds=WORKSPACE.bounds, candidates=C, settings=ModelSettings()
    )
    m.add(torch.tensor([0.0, 0.0], dtype=D), -55.0)
    assert bool((m.predict().mean == -55.0).all())
    everywhere = torch.ones(len(C), dtype=torch.bool)
    return Decision(
        m.model(),
        C,
        everywhere if allowed is None else allowed,
        torch.tensor(position, dtype=D),
        C[:0],
    )


def index_of(x: float, y: float) -> int:
    C = WORKSPACE.candidates()
    return int(((C[:, 0] == x) & (C[:, 1] == y)).nonzero()[0])


def test_ties_go_to_the_lowest_index_or_to_the_nearest_candidate():
    decision = flat_decision()
    assert VARIANTS.build("MaxMean").choose(decision) == 0  # (0, 0): the first
    nearest = VARIANTS.build({"name": "MaxMean", "ties": "nearest"})
    assert nearest.choose(decision) == index_of(4.0, 7.0)  # where the robot stands
    # Off the grid, the nearest of several equally near candidates is the lowest index.
    assert nearest.choose(flat_decision((4.5, 7.0))) == index_of(4.0, 7.0)
    assert nearest.selection == Selection(ties="nearest")


def test_nearest_ties_only_break_ties():
    decision = sample_decision()
    for name in ["MaxMean", "MaxVar", "Alpha0.5"]:
        plain = VARIANTS.build(name).choose(decision)
        assert VARIANTS.build({"name": name, "ties": "nearest"}).choose(decision) == plain


def test_a_robot_that_may_not_revisit_leaves_its_own_position():
    decision = sample_decision()  # its map peaks where the robot stands, (4, 7)
    assert VARIANTS.build("MaxMean").choose(decision) == index_of(4.0, 7.0)
    moved = VARIANTS.build({"name": "MaxMean", "revisit": False}).choose(decision)
    assert moved != index_of(4.0, 7.0)
    # Flat map, nearest ties, own position excluded: a neighbour 1 m away, the lowest.
    away = VARIANTS.build({"name": "MaxMean", "ties": "nearest", "revisit": False})
    assert away.choose(flat_decision()) == index_of(4.0, 6.0)
    # If its own position is all the robot may choose, it stays.
    only_here = torch.zeros(len(WORKSPACE.candidates()), dtype=torch.bool)
    only_here[index_of(4.0, 7.0)] = True
    assert away.choose(flat_decision(allowed=only_here)) == index_of(4.0, 7.0)


def test_every_variant_takes_the_selection_options():
    for name in VARIANTS.names():
        fields = VARIANTS.entry(name).options.model_fields
        assert {"ties", "revisit"} <= set(fields), name
    built = VARIANTS.build({"name": "UCB", "beta": 4.0, "revisit": False})
    assert built.selection == Selection(revisit=False)
    assert VARIANTS.build("UCB").selection == Selection()
