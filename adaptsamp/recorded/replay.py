"""What-if replay: the candidate a variant would have chosen after each recorded measurement.

The measurements are fed to the map in the order they were taken, the
hyperparameters re-learned after each as in a run; after each, the variant
chooses its next candidate from the map, and the choice is compared with
where the same robot actually measured next. On a simulated run's own
measurements, a replay with the run's variant chooses exactly the run's
adaptive targets.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import torch
from pydantic import ValidationError
from torch import Tensor
from tqdm import tqdm

from adaptsamp.acquisition import VARIANTS, Decision
from adaptsamp.config.schema import ModelConfig
from adaptsamp.engine.threads import one_thread
from adaptsamp.models import FieldMap
from adaptsamp.options import PositiveInt, Switch
from adaptsamp.recorded.recording import (
    OptionError,
    RecordingError,
    UnknownOptionError,
    VariantOptionError,
    option_error,
    validated,
)
from adaptsamp.recorded.survey import Survey
from adaptsamp.recorded.survey_map import model_config
from adaptsamp.registry import UnknownNameError
from adaptsamp.runs import map_for

#: The next candidate (an index) on a map, after a measurement of ``robot`` at ``position``.
Planner = Callable[[FieldMap, Tensor, Tensor, int, float], int]
#: A variant as a config names it: a name, or a mapping with a name and options.
VariantSpec = str | Mapping[str, Any]


def planner(variant: VariantSpec) -> Planner:
    """The choice of ``variant`` on a map: the one place replay calls the variants' API.

    The whole workspace is allowed and no other robot is heading anywhere (a
    recording knows no partition of a team). A variant that keeps state
    (MaxVarMaxMean's switch) keeps it across calls.

    Raises:
        RecordingError: If the variant is unknown or not adaptive;
            :class:`VariantOptionError` for a bad option of it.
    """
    try:
        chosen = VARIANTS.build(variant)
    except UnknownNameError as err:
        raise RecordingError(str(err)) from None
    except ValidationError as err:
        error = option_error(err)
        message = (
            "not an option of this variant" if isinstance(error, UnknownOptionError) else error
        )
        raise VariantOptionError(error.option, str(message)) from None
    except (TypeError, ValueError) as err:  # the variant's own checks of its options
        raise RecordingError(f"variant {VARIANTS.component(variant).title}: {err}") from None
    title = VARIANTS.component(variant).title
    if not chosen.adaptive:
        raise RecordingError(
            f"variant {VARIANTS.component(variant).name!r} is not adaptive: "
            "it has no information function to replay"
        )

    def choose(
        fmap: FieldMap, candidates: Tensor, position: Tensor, robot: int, time: float
    ) -> int:
        decision = Decision(
            model=fmap.model(),
            candidates=candidates,
            allowed=torch.ones(candidates.shape[0], dtype=torch.bool),
            position=position,
            pending=candidates[:0],
            robot=robot,
            time=time,
        )
        try:
            return chosen.choose(decision)
        except (TypeError, ValueError) as err:  # what the variant cannot do with a recording
            raise RecordingError(f"variant {title}: {err}") from None

    return choose


@dataclass(frozen=True)
class Replay:
    """A replay's table (one row per measurement) and what it says.

    Args:
        variant: The variant replayed (its title: the name, with options if any).
        survey: The measurements walked.
        table: One row per step: the measurement (``step, robot, [time,] x, y,
            value``), the variant's choice (``choice`` index, ``choice_x``,
            ``choice_y``; empty before ``start``), the same robot's next measurement (``next_step``,
            ``next_x``, ``next_y``; empty at its last), the ``distance`` between
            them, the candidate nearest to the next measurement
            (``next_candidate``) and whether it is the choice (``same_candidate``).
    """

    variant: str
    survey: Survey
    table: pd.DataFrame

    def summary(self) -> dict[str, Any]:
        """Steps, how many have a next measurement, how close the choices came to it."""
        compared = self.table.dropna(subset=["distance"])
        distance = compared["distance"]
        same = int(compared["same_candidate"].sum())
        return {
            "variant": self.variant,
            "steps": len(self.table),
            "compared": len(compared),
            "same_candidate": same,
            "same_candidate_pct": 100.0 * same / len(compared) if len(compared) else None,
            "distance_m": {
                "median": float(distance.median()) if len(compared) else None,
                "mean": float(distance.mean()) if len(compared) else None,
                "max": float(distance.max()) if len(compared) else None,
            },
            "data": self.survey.summary(),
        }

    def describe(self) -> str:
        """Two lines for the terminal."""
        s = self.summary()
        line = f"replay of {self.survey.recording.source} with {self.variant}: {s['steps']} steps"
        if not s["compared"]:
            return line + "; no step has a next measurement to compare with"
        d = s["distance_m"]
        return (
            f"{line}, {s['compared']} with a next measurement\n"
            f"distance from the choice to the next measurement: median {d['median']:.2f} m, "
            f"mean {d['mean']:.2f} m, max {d['max']:.2f} m; the same candidate at "
            f"{s['same_candidate']} of {s['compared']} steps ({s['same_candidate_pct']:.0f}%)"
        )


def _next_of_same_robot(robots: np.ndarray) -> np.ndarray:
    """For each row, the next row of the same robot, or -1."""
    following = np.full(robots.shape[0], -1, dtype=np.int64)
    last: dict[int, int] = {}
    for i in range(robots.shape[0] - 1, -1, -1):
        following[i] = last.get(int(robots[i]), -1)
        last[int(robots[i])] = i
    return following


@validated
def replay(
    survey: Survey,
    /,
    variant: VariantSpec,
    model: ModelConfig | Mapping[str, Any] | None = None,
    start: PositiveInt = 1,
    progress: Switch = False,
) -> Replay:
    """Walk ``survey`` in order and record the choice of ``variant`` after each measurement.

    Args:
        survey: The measurements, in the order they were taken.
        variant: A variant of :data:`~adaptsamp.acquisition.VARIANTS` (not the
            baseline): its name, or a mapping of its name and options
            (``{"name": "MaxVarMaxMean", "threshold": 3.0}``), as a config names it.
        model: The map, as a config's ``model:`` section (a
            :class:`~adaptsamp.config.schema.ModelConfig` or its mapping): its backend
            and how it re-learns; default: a study's default map.
        start: The first step after which the variant is asked; earlier
            measurements only feed the map. A variant with memory (MaxVarMaxMean
            switches once for good) depends on when it is first asked: to
            follow a run that opened with ``k`` non-adaptive samples, start at ``k``.
        progress: Show a progress bar on stderr.

    Raises:
        RecordingError: If the variant is unknown or not adaptive
            (:class:`VariantOptionError` for a bad option of it).
        OptionError: If ``start`` is past the last measurement (the variant
            would never be asked).
        ConfigError: If ``model`` is not a valid ``model:`` section (its key named).
    """
    if start > survey.used:
        raise OptionError(
            "start",
            f"{start} is past the recording's last measurement ({survey.used} used): "
            f"the variant would never be asked; give 1 to {survey.used}",
        )
    choose = planner(variant)
    title = VARIANTS.component(variant).title
    ws = survey.workspace
    candidates = ws.candidates()
    fmap = map_for(ModelConfig() if model is None else model_config(model), ws)
    choices = np.full(survey.used, -1, dtype=np.int64)
    robots = survey.robots.tolist()
    steps = tqdm(range(survey.used), desc="replay", unit="step", disable=not progress)
    with one_thread():
        for k in steps:
            fmap.add(survey.points[k], float(survey.values[k]))
            fmap.refit()
            if k + 1 >= start:
                time = 0.0 if survey.times is None else float(survey.times[k])
                choices[k] = choose(fmap, candidates, survey.points[k], robots[k], time)
    return Replay(title, survey, _table(survey, candidates, choices))


def _nearest(points: np.ndarray, candidates: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Index of the candidate nearest to each point (ties: the lowest index)."""
    out = np.empty(points.shape[0], dtype=np.int64)
    for i in range(0, points.shape[0], chunk):
        block = points[i : i + chunk, None, :] - candidates[None, :, :]
        out[i : i + chunk] = (block**2).sum(-1).argmin(axis=1)
    return out


def _table(survey: Survey, candidates: Tensor, choices: np.ndarray) -> pd.DataFrame:
    points = survey.points.numpy()
    cand = candidates.numpy()
    following = _next_of_same_robot(survey.robots.numpy())
    has_next = following >= 0
    next_xy = np.full_like(points, math.nan)
    next_xy[has_next] = points[following[has_next]]
    asked = choices >= 0
    chosen_xy = np.where(asked[:, None], cand[choices.clip(0)], math.nan)
    distance = np.linalg.norm(chosen_xy - next_xy, axis=1)
    nearest = np.full(points.shape[0], -1, dtype=np.int64)
    nearest[has_next] = _nearest(next_xy[has_next], cand)
    columns: dict[str, Any] = {
        "step": np.arange(1, points.shape[0] + 1),
        "robot": survey.robots.numpy(),
    }
    if survey.times is not None:
        columns["time"] = survey.times.numpy()
    columns |= {
        "x": points[:, 0],
        "y": points[:, 1],
        "value": survey.values.numpy(),
        "choice": pd.array(np.where(asked, choices, 0), dtype="Int64"),
        "choice_x": chosen_xy[:, 0],
        "choice_y": chosen_xy[:, 1],
        "next_step": pd.array(np.where(has_next, following + 1, 0), dtype="Int64"),
        "next_x": next_xy[:, 0],
        "next_y": next_xy[:, 1],
        "distance": distance,
        "next_candidate": pd.array(nearest, dtype="Int64"),
        "same_candidate": asked & has_next & (nearest == choices),
    }
    table = pd.DataFrame(columns)
    table.loc[~asked, "choice"] = pd.NA
    table.loc[~has_next, ["next_step", "next_candidate"]] = pd.NA
    return table
