"""Finding query points among the candidates, exactly."""

import torch

from adaptsamp.models.candidates import CandidateIndex, CandidatePosterior
from adaptsamp.workspace import Workspace

D = torch.float64


def test_a_grid_is_found_by_table_in_any_order_and_batch_shape():
    C = Workspace((0.0, 30.0), (-5.0, 20.0), 0.5).candidates()
    index = CandidateIndex(C)
    assert index.table is not None and index.lookup is None
    perm = torch.randperm(len(C), generator=torch.Generator().manual_seed(0))
    assert torch.equal(index.find(C[perm]), perm)
    kept = CandidatePosterior(index, torch.arange(len(C), dtype=D), -torch.arange(len(C), dtype=D))
    mean, var = kept.at(C[perm[:12]].reshape(3, 4, 2))
    assert mean.shape == (3, 4) and torch.equal(mean.reshape(-1), perm[:12].to(D))
    assert torch.equal(var, -mean)


def test_points_off_the_candidates_are_not_found():
    C = Workspace().candidates()
    index = CandidateIndex(C)
    assert index.find(torch.tensor([[0.5, 0.0]], dtype=D)) is None  # between grid lines
    assert index.find(torch.tensor([[10.0, 0.0]], dtype=D)) is None  # past the last one
    assert index.find(torch.tensor([[0.0, 0.0], [3.0, 1e-12]], dtype=D)) is None  # one is off
    assert index.find(torch.zeros(1, 3, dtype=D)) is None  # another dimension


def test_scattered_candidates_fall_back_to_a_dictionary():
    C = torch.rand(50, 2, generator=torch.Generator().manual_seed(1), dtype=D)
    index = CandidateIndex(C)
    assert index.table is None and index.lookup is not None
    assert torch.equal(index.find(C[[7, 3, 49]]), torch.tensor([7, 3, 49]))
    assert index.find(C[:2] + 1e-9) is None
