"""Conformance mixins for what decides where robots go: variants, partitions, openings."""

from __future__ import annotations

import math
from abc import abstractmethod
from functools import partial
from typing import Any

import torch
from torch import Tensor

from adaptsamp.acquisition import Decision, Variant
from adaptsamp.models import GPMap
from adaptsamp.partition import Partition
from adaptsamp.robots import UGVS, RobotSpec, StraightLine
from adaptsamp.scenarios import Opening, Request
from adaptsamp.workspace import DTYPE, Workspace

D = DTYPE
WORKSPACE = Workspace()
#: Measurements of a Wi-Fi-like field, for a map that is neither flat nor certain.
SAMPLES = [((1.0, 1.0), -50.0), ((8.0, 12.0), -60.0), ((4.0, 7.0), -30.0), ((6.0, 3.0), -42.0)]


def sample_map() -> GPMap:
    """A map of :data:`WORKSPACE` fitted to :data:`SAMPLES`."""
    m = GPMap(WORKSPACE.bounds, WORKSPACE.candidates())
    for x, y in SAMPLES:
        m.add(torch.tensor(x, dtype=D), y)
    m.refit()
    return m


def sample_decision(allowed: Tensor | None = None, pending: Tensor | None = None) -> Decision:
    """A decision on :func:`sample_map` for a robot at (4, 7) that moves in straight lines
    at 1 m/s.

    Args:
        allowed: `c` bool Tensor (default: every candidate).
        pending: `p x 2` Tensor of targets of other robots (default: none).
    """
    C = WORKSPACE.candidates()
    position = torch.tensor([4.0, 7.0], dtype=D)
    return Decision(
        model=sample_map().model(),
        candidates=C,
        allowed=torch.ones(len(C), dtype=torch.bool) if allowed is None else allowed,
        position=position,
        pending=C[:0] if pending is None else pending,
        travel=partial(StraightLine(1.0).legs, position),
    )


class VariantTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_variant` (a fresh one per call)."""

    assertEqual: Any
    assertTrue: Any

    @abstractmethod
    def create_variant(self) -> Variant:
        """The variant under test, as a run would get it."""

    def test_choice_is_an_allowed_candidate(self) -> None:
        variant = self.create_variant()
        if not variant.adaptive:
            return
        C = WORKSPACE.candidates()
        allowed = C[:, 0] >= 5  # the right half only
        index = variant.choose(sample_decision(allowed))
        self.assertTrue(isinstance(index, int) and 0 <= index < len(C))
        self.assertTrue(bool(allowed[index]), "a variant must choose an allowed candidate")

    def test_choice_is_deterministic(self) -> None:
        a, b = self.create_variant(), self.create_variant()
        if not a.adaptive:
            return
        pending = torch.tensor([[9.0, 14.0]], dtype=D)
        self.assertEqual(
            a.choose(sample_decision(pending=pending)), b.choose(sample_decision(pending=pending))
        )

    def test_acquisition_values_are_finite_with_t_batch_shape(self) -> None:
        variant = self.create_variant()
        if not variant.adaptive:
            return
        decision = sample_decision()
        values = variant.acquisition(decision)(decision.candidates.unsqueeze(-2))
        self.assertEqual(values.shape, (len(decision.candidates),))
        self.assertTrue(bool(torch.isfinite(values).all()))


def team_at(points: list[tuple[float, float]]) -> list[RobotSpec]:
    """The default UGVs, moved to ``points`` (one robot per point)."""
    base = UGVS[0]
    return [
        RobotSpec(p, base.sample_time_s, base.motion, base.cost, f"r{i}")
        for i, p in enumerate(points)
    ]


class PartitionTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_partition`."""

    assertEqual: Any
    assertTrue: Any

    #: Teams the partition is tried on (2 and 3 robots, spread and clustered).
    teams = [
        [(3.0, 2.0), (3.0, 10.0), (7.0, 7.0)],
        [(0.5, 0.5), (8.5, 13.5)],
        [(4.0, 7.0), (4.5, 7.0), (4.0, 7.5)],
    ]

    @abstractmethod
    def create_partition(self, bounds: Tensor, team: list[RobotSpec]) -> Partition:
        """The partition under test, for ``team`` over ``bounds`` (`2 x 2`)."""

    def test_cells_cover_the_workspace_without_overlap(self) -> None:
        for points in self.teams:
            team = team_at(points)
            partition = self.create_partition(WORKSPACE.bounds, team)
            positions = torch.tensor(points, dtype=D)
            cells = partition.cells(positions)
            self.assertEqual(len(cells), len(team))
            total = sum(c.area for c in cells)
            self.assertTrue(math.isclose(total, WORKSPACE.area, rel_tol=1e-9), (points, total))
            for i in range(len(cells)):
                for j in range(i):
                    self.assertTrue(cells[i].intersection(cells[j]).area < 1e-9 * WORKSPACE.area)

    def test_every_candidate_belongs_to_exactly_one_robot(self) -> None:
        C = WORKSPACE.candidates()
        for points in self.teams:
            partition = self.create_partition(WORKSPACE.bounds, team_at(points))
            positions = torch.tensor(points, dtype=D)
            member = torch.stack([partition.contains(positions, i, C) for i in range(len(points))])
            self.assertTrue(bool((member.sum(0) == 1).all()))
            labels = partition.labels(positions, C)
            self.assertTrue(torch.equal(labels, member.int().argmax(0)))

    def test_labels_agree_with_the_cells(self) -> None:
        import shapely

        C = WORKSPACE.candidates()
        for points in self.teams:
            partition = self.create_partition(WORKSPACE.bounds, team_at(points))
            positions = torch.tensor(points, dtype=D)
            cells, labels = partition.cells(positions), partition.labels(positions, C)
            for point, label in zip(C.tolist(), labels.tolist(), strict=True):
                self.assertTrue(cells[label].buffer(1e-9).covers(shapely.Point(point)))


class OpeningTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_opening`."""

    assertEqual: Any
    assertTrue: Any
    #: Most waypoints an opening that is not the baseline may yield.
    max_waypoints = 10_000

    @abstractmethod
    def create_opening(self, bounds: Tensor, start: Tensor, baseline: bool) -> Opening:
        """The opening under test, for a robot starting at `2` ``start``."""

    def _walk(self, seed: int, baseline: bool, steps: int) -> list[Tensor]:
        start = torch.tensor([4.5, 0.0], dtype=D)
        opening = self.create_opening(WORKSPACE.bounds, start, baseline)
        C = WORKSPACE.candidates()
        generator = torch.Generator().manual_seed(seed)
        position, out = start, []
        for _ in range(steps):
            request = Request(position, WORKSPACE.contains, WORKSPACE.contains(C), C, generator)
            target = opening.next_target(request)
            if target is None:
                break
            out.append(target)
            position = target
        return out

    def test_waypoints_are_finite_points_of_the_workspace(self) -> None:
        for target in self._walk(0, baseline=False, steps=self.max_waypoints + 1):
            self.assertEqual(target.shape, (2,))
            self.assertTrue(bool(torch.isfinite(target).all()))
            self.assertTrue(bool(WORKSPACE.contains(target.unsqueeze(0))))

    def test_it_ends_and_is_deterministic_under_its_generator(self) -> None:
        a = self._walk(3, baseline=False, steps=self.max_waypoints + 1)
        self.assertTrue(len(a) <= self.max_waypoints, "an opening must hand over")
        b = self._walk(3, baseline=False, steps=self.max_waypoints + 1)
        self.assertEqual([t.tolist() for t in a], [t.tolist() for t in b])
