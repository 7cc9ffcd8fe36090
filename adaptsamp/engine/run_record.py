"""Per-sample records of a run (one row per measurement) and their table form."""

from __future__ import annotations

import re
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the tables load when a run's are made: validating a config needs neither
    import pandas as pd
    import pyarrow as pa

#: The column saying whether every source of a several-source field is found.
ALL_FOUND = "all_found"


_FOUND = re.compile(r"found_(\d+)")


def found_column(j: int) -> str:
    """The column saying whether source ``j`` (0-based) is found."""
    return f"found_{j}"


def found_source(column: str) -> int | None:
    """The source ``j`` of a ``found_<j>`` column; None for any other column."""
    match = _FOUND.fullmatch(column)
    return int(match.group(1)) if match else None


@dataclass(frozen=True)
class SampleRow:
    """One measurement and the state of the map and team right after it.

    Args:
        robot: Index of the robot that measured.
        sample: Total measurements so far, this one included (1-based; rejected
            ones included).
        time_s: Simulated seconds since the start of the run.
        x: Sample location x (m).
        y: Sample location y (m).
        value: The noisy measurement.
        valid: False if ``value`` is NaN or infinite; the map left it out (and the
            map's columns are those of the last valid one, NaN before any).
        rmse: RMSE of the posterior mean against the truth on the candidates.
        variance: Mean posterior variance of ``f`` on the candidates.
        distance: Cumulative distance travelled by the team (m).
        robot_distance: Cumulative distance of the measuring robot (m).
        robot_budget_used: What the measuring robot has spent of its budget so
            far, in its cost model's unit (seconds, joules, metres).
        localized: Whether the candidate of highest posterior mean lies within 1 m
            of a source (the study's metric).
        fit_ok: False if this sample's hyperparameter fit failed (kept the old ones).
        phase: ``"opening"`` or ``"adaptive"``.
        lengthscale: Fitted RBF lengthscale, in metres.
        outputscale: Fitted signal variance (raw units^2).
        noise: Fitted noise variance (raw units^2).
        team_x: x of every robot at this moment (to redraw the partition).
        team_y: y of every robot at this moment.
        found: Per source of a field with several, whether it is found
            (:func:`adaptsamp.metrics.sources_found`); empty for one source or
            none, where ``localized`` is that metric already.
    """

    robot: int
    sample: int
    time_s: float
    x: float
    y: float
    value: float
    valid: bool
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
    found: tuple[bool, ...] = ()


#: Columns of a run's table that are not :class:`SampleRow` fields one to one.
_EXPANDED = {"found"}
#: The float columns a row with ``valid`` false may hold NaN in: the measurement, and
#: the map's columns before any valid measurement.
_FLAGGED = {"value", "rmse", "variance", "lengthscale", "outputscale", "noise"}


class NonFiniteError(ValueError):
    """A run's record holds NaN or an infinity that no column of its row explains."""


@dataclass(frozen=True)
class MapSnapshot:
    """The posterior on the candidates right after one sample.

    Kept in float32: a map is for figures, and float32 holds dBm to ~1e-5.

    Args:
        sample: The sample it follows (1-based, as :attr:`SampleRow.sample`).
        mean: `c` float32 array, posterior mean of ``f`` on the candidates.
        variance: `c` float32 array, posterior variance of ``f`` on the candidates.
    """

    sample: int
    mean: np.ndarray
    variance: np.ndarray


@dataclass
class RunRecord:
    """The trace of one run: its rows, in the order the samples were taken.

    Args:
        rows: One :class:`SampleRow` per measurement.
        info: Run-level values repeated on every row of the table (run_id, ...).
        maps: The posterior maps kept (see :attr:`RunSetup.maps_every`), in sample order.
        planning: A planning run's figures (its path length, whether every robot reached
            its end point, the seconds its planners took); empty for the reference
            study's one greedy step. The run's table repeats them on every row.
    """

    rows: list[SampleRow] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    maps: list[MapSnapshot] = field(default_factory=list)
    planning: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        """One row per sample; the ``info`` columns first.

        A run of a field with several sources also has, right after
        ``localized``, one bool column ``found_<j>`` per source ``j`` (in the
        order of the field's ``sources``) and ``all_found``. A run with one
        source has neither: its ``localized`` is both.
        """
        import pandas as pd

        # vars(), not asdict(): asdict deep-copies every row's team lists (a third of the time).
        columns = [f.name for f in fields(SampleRow) if f.name not in _EXPANDED]
        body = pd.DataFrame([vars(r) for r in self.rows], columns=columns)
        k = len(self.rows[0].found) if self.rows else 0
        if k:
            found = np.array([r.found for r in self.rows], dtype=bool).reshape(-1, k)
            at = columns.index("localized") + 1
            for j in range(k):
                body.insert(at + j, found_column(j), found[:, j])
            body.insert(at + k, ALL_FOUND, found.all(axis=1))
        for i, (key, value) in enumerate(self.info.items()):
            body.insert(i, key, [value] * len(body))
        return body

    def check_finite(self) -> None:
        """Refuse a record that would write NaN or an infinity it does not flag.

        A row may hold NaN only where it says why: a measurement that is not a
        number has ``valid`` false, and the map's columns are NaN before the
        first valid one. Anything else (an overflow to infinity in the map's
        float32 copy, a plugin's metric gone NaN) fails the run, naming where,
        rather than landing in its files.

        Raises:
            NonFiniteError: Naming the column or map and the first sample.
        """
        names = [f.name for f in fields(SampleRow) if f.type in ("float", float)]
        if self.rows:
            # One array of every float of every row (and the team's positions) at once.
            values = np.array([[getattr(r, n) for n in names] for r in self.rows])
            team = np.array([r.team_x + r.team_y for r in self.rows], dtype=float)
            flagged = np.array([n in _FLAGGED for n in names])
            invalid = np.array([r.valid is False for r in self.rows])
            bad = ~np.isfinite(values) & ~(invalid[:, None] & flagged[None, :])
            if bad.any():
                i, j = (int(k) for k in np.argwhere(bad)[0])
                row = self.rows[i]
                raise NonFiniteError(
                    f"the run's table would hold {values[i, j]} in column {names[j]!r} at "
                    f"sample {row.sample} (robot {row.robot}); a run never writes a value "
                    "that is not a finite number unless its row says why"
                )
            if not bool(np.isfinite(team).all()):
                row = self.rows[int(np.argwhere(~np.isfinite(team))[0, 0])]
                raise NonFiniteError(
                    f"the run's table would hold a non-finite team position at sample {row.sample}"
                )
        for name in ("mean", "variance"):
            if not self.maps:
                break
            stacked = np.stack([getattr(m, name) for m in self.maps])
            finite = np.isfinite(stacked)
            if not bool(finite.all()):
                k = int(np.argwhere(~finite)[0, 0])
                values = stacked[k]
                raise NonFiniteError(
                    f"the run's maps would hold {values[~finite[k]][0]} in the posterior {name} "
                    f"after sample {self.maps[k].sample} ({int((~finite[k]).sum())} of "
                    f"{values.size} candidates; float32 holds magnitudes up to 3.4e38)"
                )

    def maps_table(self) -> pa.Table:
        """One row per kept map: ``sample`` and the `c` floats of ``mean`` and ``variance``."""
        import pyarrow as pa

        # Arrow's fixed-size lists need a size > 0; a run of no sample has no row at all.
        size = len(self.maps[0].mean) if self.maps else 1

        def column(name: str) -> pa.FixedSizeListArray:
            flat = [getattr(m, name) for m in self.maps]
            values = np.concatenate(flat) if flat else np.empty(0, np.float32)
            return pa.FixedSizeListArray.from_arrays(pa.array(values, pa.float32()), size)

        samples = pa.array([m.sample for m in self.maps], pa.int32())
        return pa.table({"sample": samples, "mean": column("mean"), "variance": column("variance")})
