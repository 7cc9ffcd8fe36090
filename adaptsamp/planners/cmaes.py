"""The CMA-ES planner: a few continuous waypoints optimised on the path's information."""

from __future__ import annotations

from typing import Annotated

import numpy as np
import torch
from pydantic import Field, Strict

from adaptsamp.options import Probability
from adaptsamp.planners.interface import PLANNERS, Planner, PlanRequest
from adaptsamp.planners.paths import PathBuilder, PlannedPath

#: The most waypoints a CMA-ES plan places.
MAX_WAYPOINTS = 20
#: The most generations of one optimisation.
MAX_GENERATIONS = 1000
#: The largest population of a generation.
MAX_POPULATION = 512
Waypoints = Annotated[int, Strict(), Field(ge=1, le=MAX_WAYPOINTS)]
Generations = Annotated[int, Strict(), Field(ge=1, le=MAX_GENERATIONS)]
Population = Annotated[int, Strict(), Field(ge=2, le=MAX_POPULATION)]
StepSize = Annotated[Probability, Field(gt=0)]


class CMAESPlanner(Planner):
    """``waypoints`` points in the plane, optimised by CMA-ES (the ``cma`` package).

    A candidate is ``2 * waypoints`` coordinates in the box of the graph's nodes
    (normalised to the unit square). It becomes a path by snapping each point to
    its nearest allowed node and repairing: a waypoint after which the end
    cannot be reached within the budget is dropped (as are repeats of the
    previous node), and the excess length of the unrepaired path is a penalty,
    so the search learns to stay within the budget. A candidate's fitness is
    minus the information of the repaired path's measurements plus that penalty
    (the excess as a share of the budget, times the best information seen); a
    generation's paths are scored together. The plan is the best repaired path
    found. The search starts at random points and is seeded from the request's
    generator.

    Args:
        waypoints: Points optimised, in [1, 20].
        generations: CMA-ES iterations, in [1, 1000].
        population: Candidates per generation, in [2, 512].
        step_size: CMA-ES's initial standard deviation, a share of the box's side,
            in (0, 1].
    """

    def __init__(
        self,
        waypoints: Waypoints = 4,
        generations: Generations = 20,
        population: Population = 16,
        step_size: StepSize = 0.3,
    ) -> None:
        self.waypoints, self.generations = waypoints, generations
        self.population, self.step_size = population, step_size

    def plan(self, request: PlanRequest) -> list[int]:
        """The best repaired path's waypoints, or ``[]`` if no node is reachable."""
        builder = PathBuilder(request)
        reachable = request.reachable(request.start)
        if not bool(reachable.any()):
            return []
        nodes = request.graph.nodes
        lower = nodes.min(0).values
        side = (nodes.max(0).values - lower).clamp_min(1e-12)
        allowed = reachable.nonzero().squeeze(-1)
        unit = ((nodes[allowed] - lower) / side).numpy()
        seed = int(torch.randint(1, 2**31 - 1, (1,), generator=request.generator))
        rng = np.random.default_rng(seed)
        x0 = rng.uniform(0.0, 1.0, 2 * self.waypoints)
        import cma  # at the first plan: cma imports matplotlib's pyplot when it loads

        es = cma.CMAEvolutionStrategy(
            x0,
            self.step_size,
            {
                "seed": seed,
                "popsize": self.population,
                "maxiter": self.generations,
                "bounds": [0.0, 1.0],
                "verbose": -9,
                "verb_log": 0,
                "verb_disp": 0,
            },
        )
        best: PlannedPath | None = None
        best_score = -np.inf
        scale = 0.0
        for _ in range(self.generations):
            if es.stop():
                break
            xs = es.ask()
            paths, excess = [], []
            for x in xs:
                points = np.asarray(x).reshape(self.waypoints, 2)
                snapped = allowed[
                    torch.as_tensor(
                        ((unit[None, :, :] - points[:, None, :]) ** 2).sum(-1).argmin(-1)
                    )
                ].tolist()
                path, over = self._repair(builder, snapped)
                paths.append(path)
                excess.append(over)
            scores = builder.score(paths)
            scale = max(scale, float(scores.abs().max()))
            for path, score in zip(paths, scores.tolist(), strict=True):
                if path.waypoints and score > best_score:
                    best, best_score = path, score
            budget = request.budget if np.isfinite(request.budget) else 1.0
            fitness = [
                -score + scale * over / max(budget, 1e-12)
                for score, over in zip(scores.tolist(), excess, strict=True)
            ]
            es.tell(xs, fitness)
        return [] if best is None else list(best.waypoints)

    def _repair(self, builder: PathBuilder, snapped: list[int]) -> tuple[PlannedPath, float]:
        """The feasible path through ``snapped`` (infeasible waypoints and repeats
        dropped) and how far the path through all of them overshoots the budget."""
        request = builder.request
        path = builder.root()
        raw = request.graph.length([request.start, *snapped])
        last = snapped[-1]
        overshoot = max(0.0, raw + float(builder.to_end[last]) - request.budget)
        for node in snapped:
            if node == builder.last(path):
                continue
            longer = builder.extend(path, node)
            if builder.fits(longer):
                path = longer
        return path, overshoot


PLANNERS.add("cmaes", CMAESPlanner)
