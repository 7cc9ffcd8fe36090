"""Localisation of one source (the study's metric) and of several (found per source)."""

import pytest
import torch

from adaptsamp.metrics import localized, nearest_source, sources_found
from adaptsamp.workspace import Workspace

D = torch.float64
CANDIDATES = Workspace().candidates()


def bumps(*peaks: tuple[float, float, float]) -> torch.Tensor:
    """A posterior mean over the candidates: one Gaussian bump (x, y, height) per peak."""
    mean = torch.zeros(CANDIDATES.shape[0], dtype=D)
    for x, y, height in peaks:
        d2 = ((CANDIDATES - torch.tensor([x, y], dtype=D)) ** 2).sum(-1)
        mean += height * torch.exp(-d2 / 4.0)
    return mean


def test_one_source_found_is_the_study_metric():
    gen = torch.Generator().manual_seed(0)
    checked = {True: 0, False: 0}
    for _ in range(400):
        # Integer means make ties common: both must break them the same way.
        mean = torch.randint(0, 6, (CANDIDATES.shape[0],), generator=gen).to(D)
        source = torch.rand(1, 2, generator=gen, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
        one = localized(mean, CANDIDATES, source)
        found = sources_found(mean, CANDIDATES, source)
        assert found.shape == (1,) and found.dtype == torch.bool
        assert bool(found[0]) == one
        checked[one] += 1
    source = torch.tensor([[4.0, 7.0]], dtype=D)
    peaked = bumps((4, 7, 10.0))
    assert localized(peaked, CANDIDATES, source) and bool(sources_found(peaked, CANDIDATES, source))
    assert checked[True] > 0 and checked[False] > 0


def test_each_source_is_judged_on_the_candidates_nearest_to_it():
    sources = torch.tensor([[2.0, 2.0], [7.0, 12.0]], dtype=D)
    # A tall peak on source 0 and a low one on source 1: both found, though the
    # map's argmax is only at source 0.
    mean = bumps((2, 2, 10.0), (7, 12, 1.0))
    assert sources_found(mean, CANDIDATES, sources).tolist() == [True, True]
    # The low peak 3 m off source 1: source 1 is missed, source 0 still found.
    mean = bumps((2, 2, 10.0), (7, 9, 1.0))
    assert sources_found(mean, CANDIDATES, sources).tolist() == [True, False]
    # The study's metric only looks at the map's argmax.
    assert localized(mean, CANDIDATES, sources)
    # A map peaked between the sources finds neither.
    mean = bumps((4.5, 7, 5.0))
    assert sources_found(mean, CANDIDATES, sources).tolist() == [False, False]
    assert not localized(mean, CANDIDATES, sources)


def test_the_radius_is_inclusive_and_sources_may_sit_between_candidates():
    mean = bumps((3, 3, 1.0))  # argmax candidate (3, 3)
    on_edge = torch.tensor([[3.0, 4.0], [8.0, 13.0]], dtype=D)
    assert sources_found(mean, CANDIDATES, on_edge).tolist()[0] is True
    beyond = torch.tensor([[3.0, 4.01], [8.0, 13.0]], dtype=D)
    assert sources_found(mean, CANDIDATES, beyond).tolist()[0] is False
    off_grid = torch.tensor([[3.5, 3.5], [8.0, 13.0]], dtype=D)  # 0.71 m from (3, 3)
    assert sources_found(mean, CANDIDATES, off_grid).tolist()[0] is True
    assert sources_found(mean, CANDIDATES, off_grid, radius=0.5).tolist()[0] is False


def test_nearest_source_ties_go_to_the_lower_index_and_duplicates_are_not_found():
    sources = torch.tensor([[0.0, 7.0], [9.0, 7.0]], dtype=D)
    cells = nearest_source(CANDIDATES, sources)
    assert cells.shape == (CANDIDATES.shape[0],)
    left = CANDIDATES[:, 0] <= 4.0
    assert (cells[left] == 0).all() and (cells[~left] == 1).all()
    tie = torch.tensor([[4.5, 7.0]], dtype=D)
    assert nearest_source(tie, sources).tolist() == [0]
    twice = torch.tensor([[4.0, 7.0], [4.0, 7.0]], dtype=D)
    assert sources_found(bumps((4, 7, 1.0)), CANDIDATES, twice).tolist() == [True, False]


def test_no_sources_nothing_found():
    none = torch.empty(0, 2, dtype=D)
    mean = bumps((4, 7, 1.0))
    assert sources_found(mean, CANDIDATES, none).shape == (0,)
    assert localized(mean, CANDIDATES, none) is False


def test_a_source_estimate_is_judged_instead_of_the_peak():
    from adaptsamp.metrics import source_error

    candidates = torch.tensor([[0.0, 0.0], [5.0, 5.0]], dtype=torch.float64)
    mean = torch.tensor([1.0, 0.0], dtype=torch.float64)  # the peak is at the origin
    sources = torch.tensor([[5.0, 5.0]], dtype=torch.float64)
    assert not localized(mean, candidates, sources)
    near = torch.tensor([5.3, 5.4], dtype=torch.float64)
    assert localized(mean, candidates, sources, estimate=near)
    assert not localized(mean, candidates, sources, radius=0.4, estimate=near)
    assert source_error(near, sources) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="a field with a source"):
        source_error(near, torch.empty(0, 2, dtype=torch.float64))
