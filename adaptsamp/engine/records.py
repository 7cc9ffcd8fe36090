"""Per-sample records of a run (one row per measurement) and their table form."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import pandas as pd


@dataclass(frozen=True)
class SampleRow:
    """One measurement and the state of the map and team right after it.

    Args:
        robot: Index of the robot that measured.
        sample: Total measurements so far, this one included (1-based).
        time_s: Simulated seconds since the start of the run.
        x: Sample location x (m).
        y: Sample location y (m).
        value: The noisy measurement.
        rmse: RMSE of the posterior mean against the truth on the candidates.
        variance: Mean posterior variance of ``f`` on the candidates.
        distance: Cumulative distance travelled by the team (m).
        robot_distance: Cumulative distance of the measuring robot (m).
        robot_budget_used: What the measuring robot has spent of its budget so
            far, in its cost model's unit (seconds, joules, metres).
        localized: Whether the argmax of the mean lies within 1 m of the source.
        fit_ok: False if this sample's hyperparameter fit failed (kept the old ones).
        phase: ``"opening"`` or ``"adaptive"``.
        lengthscale: Fitted RBF lengthscale, in metres.
        outputscale: Fitted signal variance (raw units^2).
        noise: Fitted noise variance (raw units^2).
        team_x: x of every robot at this moment (to redraw the partition).
        team_y: y of every robot at this moment.
    """

    robot: int
    sample: int
    time_s: float
    x: float
    y: float
    value: float
    rmse: float
    variance: float
    distance: float
    robot_distance: float
    robot_budget_used: float
    localized: bool
    fit_ok: bool
    phase: str
    lengthscale: float
    outputscale: float
    noise: float
    team_x: list[float]
    team_y: list[float]


@dataclass
class RunRecord:
    """The trace of one run: its rows, in the order the samples were taken.

    Args:
        rows: One :class:`SampleRow` per measurement.
        info: Run-level values repeated on every row of the table (run_id, ...).
    """

    rows: list[SampleRow] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        """One row per sample; the ``info`` columns first."""
        # vars(), not asdict(): asdict deep-copies every row's team lists (a third of the time).
        columns = [f.name for f in fields(SampleRow)]
        body = pd.DataFrame([vars(r) for r in self.rows], columns=columns)
        for i, (key, value) in enumerate(self.info.items()):
            body.insert(i, key, [value] * len(body))
        return body
