"""Variants from any BoTorch acquisition: options from its signature, pending points passed."""

import torch

from adaptsamp.acquisition import VARIANTS, acquisition_variant
from adaptsamp.acquisition.standard import UCB
from adaptsamp.testing.decisions import sample_decision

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
