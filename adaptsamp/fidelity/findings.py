"""The reference study's nine findings, each tested on a study's results: the fidelity table.

Every finding is a :class:`Finding`: its number, its statement in the study's
words and a rule that reads a study's tables and returns a :class:`Verdict`
(holds / does not hold / not applicable) with the figures it rests on. The
rules are written to follow the words of the statement: "in every scenario"
is checked scenario by scenario, "as alpha falls" along the five alpha
variants in order, "lowest" against every other adaptive variant. A tie is
not a win: "MaxMean localises worst" does not hold when every variant
localises every run.

``evaluate(results, n2)`` returns the table (one row per finding) and
``to_markdown`` renders it; ``adaptsamp fidelity DIR [--n2 DIR2]`` prints it.
``matrix`` sets several studies' tables side by side (the sensitivity study:
one study per setting of the open modelling choices), as ``adaptsamp fidelity
DIR DIR ... [--n2 DIR2 DIR2 ...]`` prints it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from adaptsamp.config.errors import ConfigError
from adaptsamp.config.schema import DEFAULT_FIELD, WorkspaceConfig
from adaptsamp.fields import FIELDS
from adaptsamp.registry import UnknownNameError
from adaptsamp.study.results import StudyResults
from adaptsamp.study.summary import final_rows, localization, summarize

HOLDS, FAILS, NOT_APPLICABLE = "holds", "does not hold", "not applicable"
#: The five weighted variants from pure exploitation to pure exploration (alpha falling).
ALPHA_ORDER = ("MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25", "MaxVar")
#: Variants that consult the map: the alpha family and the switching one.
ADAPTIVE = (*ALPHA_ORDER, "MaxVarMaxMean")
HIGH_ALPHA = ("MaxMean", "Alpha0.75")
HIGH_BETA = ("Alpha0.25", "MaxVar")
SINGLE_ROBOT = ("HT", "RW")
TEAMS = ("FVP", "DVP")
#: The study's localisation checkpoint of finding 6.
TEAM_CHECKPOINT = "25"
#: Grid step of the variance-against-time curves (simulated seconds).
CURVE_STEP_S = 1.0
#: A variance curve has converged once it stays within this share of its fall of its end.
SETTLING_BAND = 0.1
#: Findings whose orderings finding 9 asks to see again at n = 2.
ORDERING_FINDINGS = (1, 2, 3, 4, 7)
TABLE_COLUMNS = ["finding", "statement", "verdict", "checks", "figures"]


@dataclass(frozen=True)
class Verdict:
    """What a rule concludes and the figures it rests on.

    Args:
        verdict: :data:`HOLDS`, :data:`FAILS` or :data:`NOT_APPLICABLE`.
        figures: The numbers the verdict rests on, one short clause each.
        passed: How many of the finding's checks pass (a scenario's ordering, a
            variant's comparison, ...).
        checked: How many checks there are.
    """

    verdict: str
    figures: tuple[str, ...] = ()
    passed: int = 0
    checked: int = 0

    @classmethod
    def of(cls, checks: Sequence[bool], figures: Sequence[str]) -> Verdict:
        """:data:`HOLDS` if every one of the finding's ``checks`` passes, else :data:`FAILS`."""
        passed = sum(bool(c) for c in checks)
        ok = bool(checks) and passed == len(checks)
        return cls(HOLDS if ok else FAILS, tuple(figures), passed, len(checks))

    @classmethod
    def missing(cls, what: str) -> Verdict:
        """Not applicable: the study lacks ``what``."""
        return cls(NOT_APPLICABLE, (f"needs {what}",))


@dataclass(frozen=True)
class StudyTables:
    """The tables a rule reads: per-sample steps and the two tables derived from them.

    Args:
        steps: One row per sample of every run (``StudyResults.steps``).
        summary: Per (scenario, variant) final statistics.
        localization: Per (scenario, variant, checkpoint) accuracy.
        bounds: ``((x_lo, x_hi), (y_lo, y_hi))`` of the workspace (its corners
            are the study's far sources).
        exponent: The field's path-loss exponent, if known.
    """

    steps: pd.DataFrame
    summary: pd.DataFrame
    localization: pd.DataFrame
    bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 9.0), (0.0, 14.0))
    exponent: float | None = None
    _finals: pd.DataFrame | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_steps(
        cls,
        steps: pd.DataFrame,
        bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 9.0), (0.0, 14.0)),
        exponent: float | None = None,
    ) -> StudyTables:
        """Derive the summary and localisation tables as a study does."""
        return cls(steps, summarize(steps), localization(steps), bounds, exponent)

    @classmethod
    def from_results(cls, results: StudyResults) -> StudyTables:
        """The tables of a study read back with :func:`adaptsamp.load_results`."""
        config = results.manifest.config
        ws = WorkspaceConfig.model_validate(config.get("workspace", {}))
        exponent = _path_loss_exponent(config.get("field", DEFAULT_FIELD))
        return cls(
            results.steps,
            results.summary,
            results.localization,
            (tuple(ws.x), tuple(ws.y)),  # type: ignore[arg-type]
            exponent,
        )

    def scenarios(self, among: Sequence[str] | None = None) -> list[str]:
        """The scenarios of the study (those of ``among`` only, in its order)."""
        have = list(dict.fromkeys(self.summary["scenario"])) if len(self.summary) else []
        return have if among is None else [s for s in among if s in have]

    def metric(self, scenario: str, metric: str) -> dict[str, float]:
        """``variant -> mean final metric`` (``samples``, ``rmse``, ...) in ``scenario``."""
        rows = self.summary[self.summary["scenario"] == scenario]
        return dict(zip(rows["variant"], rows[f"{metric}_mean"].astype(float), strict=True))

    def accuracy(self, scenario: str, checkpoint: str | None = None) -> dict[str, float]:
        """``variant -> localisation accuracy (%)`` at ``checkpoint``, or averaged over all."""
        rows = self.localization[self.localization["scenario"] == scenario]
        if checkpoint is not None:
            rows = rows[rows["checkpoint"] == checkpoint]
        means = rows.groupby("variant", sort=False)["accuracy_pct"].mean()
        return {str(k): float(v) for k, v in means.items()}

    def finals(self) -> pd.DataFrame:
        """The last row of every run."""
        if self._finals is None:
            object.__setattr__(self, "_finals", final_rows(self.steps))
        assert self._finals is not None
        return self._finals


def _path_loss_exponent(field_spec: Any) -> float | None:
    """The study's path-loss exponent: its field's option, or that option's default."""
    if isinstance(field_spec, Mapping) and "name" not in field_spec:
        field_spec = {"name": DEFAULT_FIELD, **field_spec}
    try:
        component = FIELDS.component(field_spec, partial=True)
        options = FIELDS.entry(component.name).validate(component.options, partial=True)
    except (UnknownNameError, ValueError, TypeError):
        return None
    value = options.get("path_loss_exponent")
    return None if value is None else float(value)


@dataclass(frozen=True)
class Finding:
    """One of the reference study's findings and the rule that tests it.

    Args:
        number: Its number (1-9).
        statement: The finding in the study's words.
        rule: Reads the study's tables (and the n = 2 study's, or None).
    """

    number: int
    statement: str
    rule: Callable[[StudyTables, StudyTables | None], Verdict]


# Helpers ---------------------------------------------------------------------
def _fmt(value: float) -> str:
    if not math.isfinite(value):
        return str(value)
    return f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}"


def _seq(values: dict[str, float], order: Sequence[str]) -> str:
    return " < ".join(_fmt(values[v]) for v in order)


def _extreme(
    values: dict[str, float], best: str, others: Sequence[str], lowest: bool
) -> tuple[bool, str]:
    """Whether ``best`` is at least as low (high) as every other, and the runner-up."""
    rivals = {v: values[v] for v in others if v in values and v != best}
    if not rivals:
        return True, "no other variant"
    pick = min if lowest else max
    runner = pick(rivals, key=lambda v: rivals[v])
    ok = values[best] <= rivals[runner] if lowest else values[best] >= rivals[runner]
    return ok, f"{_fmt(values[best])} vs {runner} {_fmt(rivals[runner])}"


def _worst_not_tied(
    values: dict[str, float], best: str, others: Sequence[str], lowest: bool
) -> tuple[bool, str]:
    """Whether ``best`` is at least as low (high) as every other and not merely tied
    with all of them: a measure on which every variant scores the same ranks none."""
    rivals = [values[v] for v in others if v in values and v != best and not math.isnan(values[v])]
    if not rivals:
        return False, "no other variant"
    x = values[best]
    ok = (
        (x <= min(rivals) and x < max(rivals)) if lowest else (x >= max(rivals) and x > min(rivals))
    )
    return ok, f"{_fmt(x)} vs others {_fmt(min(rivals))}-{_fmt(max(rivals))}"


def _strictly(values: Sequence[float], rising: bool) -> bool:
    pairs = zip(values, values[1:], strict=False)
    return all(b > a for a, b in pairs) if rising else all(b < a for a, b in pairs)


def _mark(ok: bool) -> str:
    return "ok" if ok else "NO"


def variance_curve(steps: pd.DataFrame, grid: np.ndarray) -> np.ndarray:
    """Mean over runs of the mean posterior variance at each time of ``grid``.

    Each run's variance holds from one sample to the next and after its last
    (a stopped run keeps its map); before its first sample it is infinite
    (the map has no data yet).

    Args:
        steps: The rows of the runs to average.
        grid: `g` times in simulated seconds.

    Returns:
        `g` array.
    """
    total = np.zeros(len(grid))
    runs = steps.groupby("run_id", sort=False)
    for _, run in runs:
        times = run["time_s"].to_numpy(dtype=float)
        values = run["variance"].to_numpy(dtype=float)
        at = np.searchsorted(times, grid, side="right") - 1
        total += np.where(at >= 0, values[np.maximum(at, 0)], np.inf)
    return total / max(runs.ngroups, 1)


def settling_time(steps: pd.DataFrame) -> float:
    """When a group of runs' mean variance curve converges: the time after which it
    stays within :data:`SETTLING_BAND` of its total fall from its final value.

    This is the usual settling time of a step response, measured on the fall
    from the curve's first value (after every run's first sample) to its
    last. A curve that keeps falling until its runs end settles late; one that
    drops at once and then stalls settles early, whatever value it stalls at.

    Args:
        steps: The rows of the group's runs.

    Returns:
        Simulated seconds.
    """
    grid = np.arange(0.0, float(steps["time_s"].max()) + CURVE_STEP_S, CURVE_STEP_S)
    curve = variance_curve(steps, grid)
    finite = np.flatnonzero(np.isfinite(curve))
    first, final = float(curve[finite[0]]), float(curve[-1])
    outside = np.flatnonzero(~(np.abs(curve - final) <= SETTLING_BAND * abs(first - final)))
    return float(grid[min(outside[-1] + 1, len(grid) - 1)]) if outside.size else 0.0


def _group(steps: pd.DataFrame, scenario: str, variant: str) -> pd.DataFrame:
    return steps[(steps["scenario"] == scenario) & (steps["variant"] == variant)]


def repeat_share(steps: pd.DataFrame) -> float:
    """Share of the adaptive samples taken where the run had already measured."""
    shares = []
    for _, run in steps.groupby("run_id", sort=False):
        points = list(zip(run["x"].round(9), run["y"].round(9), strict=True))
        adaptive = (run["phase"] == "adaptive").to_numpy()
        seen: set[tuple[float, float]] = set()
        repeats = taken = 0
        for point, is_adaptive in zip(points, adaptive, strict=True):
            if is_adaptive:
                taken += 1
                repeats += point in seen
            seen.add(point)
        if taken:
            shares.append(repeats / taken)
    return float(np.mean(shares)) if shares else math.nan


# The rules ---------------------------------------------------------------------
def _maxvar_extremes(t: StudyTables, n2: StudyTables | None) -> Verdict:
    scenarios = [s for s in t.scenarios() if "MaxVar" in t.metric(s, "variance")]
    if not scenarios:
        return Verdict.missing("the MaxVar variant")
    oks, figures = [], []
    for s in scenarios:
        checks = [
            ("variance lowest", *_extreme(t.metric(s, "variance"), "MaxVar", ADAPTIVE, True)),
            ("distance longest", *_extreme(t.metric(s, "distance"), "MaxVar", ADAPTIVE, False)),
            ("samples fewest", *_extreme(t.metric(s, "samples"), "MaxVar", ADAPTIVE, True)),
        ]
        oks += [ok for _, ok, _ in checks]
        figures.append(f"{s}: " + "; ".join(f"{n} {_mark(ok)} ({f})" for n, ok, f in checks))
    return Verdict.of(oks, figures)


def _maxmean_worst(t: StudyTables, n2: StudyTables | None) -> Verdict:
    scenarios = [s for s in t.scenarios() if "MaxMean" in t.metric(s, "rmse")]
    if not scenarios:
        return Verdict.missing("the MaxMean variant")
    oks, figures = [], []
    for s in scenarios:
        acc = t.accuracy(s)
        shares = {
            v: repeat_share(_group(t.steps, s, v)) for v in ADAPTIVE if v in t.metric(s, "rmse")
        }
        checks = [
            ("distance shortest", *_extreme(t.metric(s, "distance"), "MaxMean", ADAPTIVE, True)),
            ("RMSE highest", *_extreme(t.metric(s, "rmse"), "MaxMean", ADAPTIVE, False)),
            ("variance highest", *_extreme(t.metric(s, "variance"), "MaxMean", ADAPTIVE, False)),
            ("localises worst (%)", *_worst_not_tied(acc, "MaxMean", ADAPTIVE, True)),
            ("repeats most", *_worst_not_tied(shares, "MaxMean", ADAPTIVE, False)),
        ]
        oks += [ok for _, ok, _ in checks]
        figures.append(f"{s}: " + "; ".join(f"{n} {_mark(ok)} ({f})" for n, ok, f in checks))
    return Verdict.of(oks, figures)


def _alpha_order(t: StudyTables, n2: StudyTables | None) -> Verdict:
    scenarios = [s for s in t.scenarios() if set(ALPHA_ORDER) <= set(t.metric(s, "distance"))]
    if not scenarios:
        return Verdict.missing("the five alpha variants in one scenario")
    oks, figures = [], []
    for s in scenarios:
        dist, samples = t.metric(s, "distance"), t.metric(s, "samples")
        d_ok = _strictly([dist[v] for v in ALPHA_ORDER], rising=True)
        n_ok = _strictly([samples[v] for v in ALPHA_ORDER], rising=False)
        oks += [d_ok, n_ok]
        figures.append(
            f"{s}: distance {_mark(d_ok)} ({_seq(dist, ALPHA_ORDER)}); samples {_mark(n_ok)} "
            f"({' > '.join(_fmt(samples[v]) for v in ALPHA_ORDER)})"
        )
    return Verdict.of(oks, figures)


def _first_adaptive(steps: pd.DataFrame) -> dict[tuple[float, float, int], tuple[float, float]]:
    """``(source_x, source_y, trial) -> (x, y)`` of each run's first adaptive sample."""
    first = steps[steps["phase"] == "adaptive"].groupby("run_id", sort=False).head(1)
    return {
        (float(r.source_x), float(r.source_y), int(r.trial)): (float(r.x), float(r.y))
        for r in first.itertuples()
    }


def _switching_explores(t: StudyTables, n2: StudyTables | None) -> Verdict:
    dist = t.metric("HT", "distance") if "HT" in t.scenarios() else {}
    if not {"Alpha0.25", "MaxVar", "MaxVarMaxMean"} <= set(dist):
        return Verdict.missing("HT with Alpha0.25, MaxVar and MaxVarMaxMean")
    lo, hi = sorted((dist["Alpha0.25"], dist["MaxVar"]))
    between = lo < dist["MaxVarMaxMean"] < hi
    # "Explores first": common random numbers give a cell's runs the same data until
    # their paths part, so a run that explores first makes MaxVar's first choice.
    switching = _first_adaptive(_group(t.steps, "HT", "MaxVarMaxMean"))
    maxvar = _first_adaptive(_group(t.steps, "HT", "MaxVar"))
    same = [switching[k] == maxvar[k] for k in switching if k in maxvar]
    explores = 2 * sum(same) > len(same)
    return Verdict.of(
        [between, explores],
        [
            f"HT distance: Alpha0.25 {_fmt(dist['Alpha0.25'])}, MaxVarMaxMean "
            f"{_fmt(dist['MaxVarMaxMean'])}, MaxVar {_fmt(dist['MaxVar'])} ({_mark(between)})",
            f"explores first (MaxVar's first adaptive sample) in {sum(same)} of {len(same)} "
            f"runs ({_mark(explores)})",
        ],
    )


def _dvp_vs_fvp(t: StudyTables, n2: StudyTables | None) -> Verdict:
    if t.scenarios(TEAMS) != list(TEAMS):
        return Verdict.missing("both FVP and DVP")
    f_dist, d_dist = t.metric("FVP", "distance"), t.metric("DVP", "distance")
    f_var, d_var = t.metric("FVP", "variance"), t.metric("DVP", "variance")
    # The baseline is left out: its random walk travels 3 m a sample in both, by construction.
    variants = [v for v in ADAPTIVE if v in f_dist and v in d_dist]
    if not variants:
        return Verdict.missing("an adaptive variant run in both FVP and DVP")
    shorter = [v for v in variants if d_dist[v] < f_dist[v]]
    better = [v for v in variants if f_var[v] < d_var[v]]
    faster = []
    for v in variants:
        if settling_time(_group(t.steps, "FVP", v)) < settling_time(_group(t.steps, "DVP", v)):
            faster.append(v)
    n = len(variants)
    checks = [v in shorter for v in variants] + [v in better for v in variants]
    checks += [v in faster for v in variants]

    def pairs(a: dict[str, float], b: dict[str, float]) -> str:
        return ", ".join(f"{v} {_fmt(a[v])}/{_fmt(b[v])}" for v in variants)

    return Verdict.of(
        checks,
        [
            f"DVP shorter in {len(shorter)} of {n} (DVP/FVP m: {pairs(d_dist, f_dist)})",
            f"FVP lower variance in {len(better)} of {n} (FVP/DVP: {pairs(f_var, d_var)})",
            f"FVP converges first in {len(faster)} of {n}",
        ],
    )


def _teams_localise_faster(t: StudyTables, n2: StudyTables | None) -> Verdict:
    singles, teams = t.scenarios(SINGLE_ROBOT), t.scenarios(TEAMS)
    if not singles or not teams:
        return Verdict.missing("a single-robot and a team scenario")
    at = {s: t.accuracy(s, TEAM_CHECKPOINT) for s in [*singles, *teams]}
    adaptive = {s: [a[v] for v in ADAPTIVE if v in a] for s, a in at.items()}
    if not all(adaptive.values()):
        return Verdict.missing("adaptive variants")
    per = {s: float(np.mean(v)) for s, v in adaptive.items()}
    single, team = np.mean([per[s] for s in singles]), np.mean([per[s] for s in teams])
    ok = bool(team > single)
    return Verdict.of(
        [ok],
        [
            f"accuracy at {TEAM_CHECKPOINT} samples, mean of the adaptive variants: "
            + ", ".join(f"{s} {_fmt(per[s])}%" for s in [*singles, *teams]),
            f"teams {_fmt(float(team))}% vs one robot {_fmt(float(single))}% ({_mark(ok)})",
        ],
    )


def _baselines(t: StudyTables, n2: StudyTables | None) -> Verdict:
    figures, oks = [], []
    have = {s: set(t.metric(s, "samples")) for s in t.scenarios(SINGLE_ROBOT)}
    if "baseline" in have.get("HT", set()):
        samples, var = t.metric("HT", "samples"), t.metric("HT", "variance")
        s_ok, s_fig = _extreme(samples, "baseline", ADAPTIVE, lowest=True)
        v_ok, v_fig = _extreme(var, "baseline", ADAPTIVE, lowest=False)
        oks += [s_ok, v_ok]
        figures.append(
            f"HT baseline: fewest samples {_mark(s_ok)} ({s_fig}); "
            f"highest variance {_mark(v_ok)} ({v_fig})"
        )
    if "baseline" in have.get("RW", set()):
        variants = [v for v in have["RW"] if v in (*ADAPTIVE, "baseline")]
        times = {v: settling_time(_group(t.steps, "RW", v)) for v in variants}
        rivals = {v: s for v, s in times.items() if v != "baseline"}
        runner = max(rivals, key=lambda v: rivals[v]) if rivals else None
        ok = runner is None or times["baseline"] > rivals[runner]
        oks.append(ok)
        vs = f"vs {runner} {_fmt(rivals[runner])} s" if runner else "no other variant"
        figures.append(f"RW baseline converges last {_mark(ok)} ({_fmt(times['baseline'])} s {vs})")
    if not oks:
        return Verdict.missing("the baseline in HT or RW")
    return Verdict.of(oks, figures)


def _is_corner(x: float, y: float, bounds: tuple[tuple[float, float], ...]) -> bool:
    return x in bounds[0] and y in bounds[1]


def _far_sources(t: StudyTables, n2: StudyTables | None) -> Verdict:
    finals = t.finals()
    finals = finals[finals["source_x"].notna()]
    if finals.empty:
        return Verdict.missing("runs with a source")
    corner = np.array(
        [
            _is_corner(x, y, t.bounds)
            for x, y in zip(finals["source_x"], finals["source_y"], strict=True)
        ]
    )
    if corner.all() or not corner.any():
        return Verdict.missing("both a corner source and a source off the corners")
    # Localisation at the last sample, pooled over the scenarios.
    runs = finals.assign(corner=corner, localized=finals["localized"].astype(float))
    acc = runs.groupby(["variant", "corner"])["localized"].mean() * 100.0
    oks, figures = [], []
    for variants, hurt in ((HIGH_ALPHA, True), (HIGH_BETA, False)):
        for v in variants:
            if (v, True) not in acc or (v, False) not in acc:
                continue
            far, near = float(acc[(v, True)]), float(acc[(v, False)])
            ok = far < near if hurt else far >= near
            oks.append(ok)
            word = "hurt" if hurt else "unaffected"
            figures.append(f"{v} {word} {_mark(ok)} (corners {_fmt(far)}% vs {_fmt(near)}%)")
    if not oks:
        return Verdict.missing("a high-alpha or high-beta variant")
    return Verdict.of(oks, ["localised at the last sample: " + "; ".join(figures)])


def _lower_exponent(t: StudyTables, n2: StudyTables | None) -> Verdict:
    if n2 is None:
        return Verdict.missing("the n = 2 study (--n2)")
    cells = [
        (s, v)
        for s in n2.scenarios()
        if s in t.scenarios()
        for v in n2.metric(s, "rmse")
        if v in t.metric(s, "rmse")
    ]
    if not cells:
        return Verdict.missing("a (scenario, variant) run in both studies")
    rmse_ok = [n2.metric(s, "rmse")[v] < t.metric(s, "rmse")[v] for s, v in cells]
    var_ok = [n2.metric(s, "variance")[v] < t.metric(s, "variance")[v] for s, v in cells]
    rmse, var = sum(rmse_ok), sum(var_ok)
    # "Still": the orderings that hold at n = 3 (on the n = 2 study's scenarios) hold at n = 2.
    shared = [s for s in t.scenarios() if s in n2.scenarios()]
    t_shared = _restrict(t, shared)
    kept: list[str] = []
    lost: list[str] = []
    for finding in FINDINGS:
        if finding.number in ORDERING_FINDINGS:
            before = finding.rule(t_shared, None).verdict
            after = finding.rule(n2, None).verdict
            if before == HOLDS:
                (kept if after == HOLDS else lost).append(str(finding.number))
    return Verdict.of(
        [*rmse_ok, *var_ok, *(n in kept for n in kept + lost)],
        [
            f"n = 2 lower RMSE in {rmse} of {len(cells)} cells, lower variance in {var} of "
            f"{len(cells)}",
            f"orderings holding at n = 3 that hold at n = 2: {', '.join(kept) or 'none'}"
            + (f"; lost: {', '.join(lost)}" if lost else ""),
        ],
    )


def _restrict(t: StudyTables, scenarios: Sequence[str]) -> StudyTables:
    keep = t.steps["scenario"].isin(scenarios)
    return StudyTables.from_steps(t.steps[keep], t.bounds, t.exponent)


#: The reference study's findings, as its text states them, with their rules.
FINDINGS: tuple[Finding, ...] = (
    Finding(
        1,
        "MaxVar gives the lowest variance and the longest distance, and takes the fewest "
        "samples, in every scenario.",
        _maxvar_extremes,
    ),
    Finding(
        2,
        "MaxMean gives the shortest distance and the highest RMSE and variance; it localises "
        "worst of the adaptive variants, sampling repeatedly at a local maximum.",
        _maxmean_worst,
    ),
    Finding(
        3,
        "Distance rises and samples fall as alpha falls (MaxMean, Alpha0.75, Alpha0.5, "
        "Alpha0.25, MaxVar), in every scenario, HT included.",
        _alpha_order,
    ),
    Finding(
        4,
        "MaxVarMaxMean explores first: in HT its distance lies between Alpha0.25's and MaxVar's.",
        _switching_explores,
    ),
    Finding(
        5,
        "DVP travels less than FVP for all variants; FVP gives the better variance and faster "
        "convergence.",
        _dvp_vs_fvp,
    ),
    Finding(
        6,
        "Teams localise the source faster than one robot (after 25 samples).",
        _teams_localise_faster,
    ),
    Finding(
        7,
        "The HT baseline takes few samples and ends with poor variance; the random-walk "
        "baseline converges last.",
        _baselines,
    ),
    Finding(
        8,
        "Far sources (the corners) hurt the high-alpha variants; the high-beta variants are "
        "unaffected.",
        _far_sources,
    ),
    Finding(
        9,
        "With n = 2 every variant does better (lower RMSE and variance) than with n = 3, and "
        "the orderings above still hold.",
        _lower_exponent,
    ),
)


def evaluate_tables(tables: StudyTables, n2: StudyTables | None = None) -> pd.DataFrame:
    """One row per finding: ``finding, statement, verdict, figures``.

    Args:
        tables: The main study's tables (n = 3).
        n2: The n = 2 study's tables, for finding 9 (else it is not applicable).
    """
    rows = []
    for finding in FINDINGS:
        verdict = (
            finding.rule(tables, n2) if len(tables.steps) else Verdict.missing("complete runs")
        )
        rows.append(
            {
                "finding": finding.number,
                "statement": finding.statement,
                "verdict": verdict.verdict,
                "checks": f"{verdict.passed}/{verdict.checked}",
                "figures": " | ".join(verdict.figures),
            }
        )
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


def evaluate(results: StudyResults, n2: StudyResults | None = None) -> pd.DataFrame:
    """The fidelity table of a study (and of its n = 2 repeat, for finding 9).

    Raises:
        ConfigError: If a study has no complete run, or the n = 2 study has the
            main study's path-loss exponent.
    """
    for study, flag in ((results, "DIR"), (n2, "--n2")):
        if study is not None and not len(study.steps):
            raise ConfigError(f"{flag} {study.out}: the study has no complete run")
    tables = StudyTables.from_results(results)
    other = StudyTables.from_results(n2) if n2 is not None else None
    other_out = n2.out if n2 is not None else None
    if other is not None and other.exponent is not None and other.exponent == tables.exponent:
        raise ConfigError(
            f"--n2 {other_out}: its field.path_loss_exponent is {other.exponent:g}, "
            "the same as DIR's; give the repeat with n = 2"
        )
    return evaluate_tables(tables, other)


def to_markdown(table: pd.DataFrame) -> str:
    """The fidelity table as a Markdown table (figures joined by ``<br>``)."""
    lines = ["| # | finding | verdict | checks | figures |", "|---|---|---|---|---|"]
    for row in table.itertuples():
        figures = str(row.figures).replace(" | ", "<br>").replace("|", "\\|")
        lines.append(
            f"| {row.finding} | {row.statement} | {row.verdict} | {row.checks} | {figures} |"
        )
    return "\n".join(lines) + "\n"


#: How the matrix of several studies writes each verdict.
MARKS = {HOLDS: "yes", FAILS: "no", NOT_APPLICABLE: "n/a"}


def matrix(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """The fidelity tables of several studies side by side: one row per finding, one
    column per study (``yes 12/12``, ``no 5/8``, ``n/a 0/0``) and a last row, ``holds``,
    counting the findings that hold.

    Args:
        tables: ``label -> evaluate(...)``'s table, in column order.
    """
    rows: dict[str, list[str]] = {str(f.number): [] for f in FINDINGS}
    rows["holds"] = []
    for table in tables.values():
        for row in table.itertuples():
            rows[str(row.finding)].append(f"{MARKS[row.verdict]} {row.checks}")
        rows["holds"].append(str(int((table["verdict"] == HOLDS).sum())))
    return pd.DataFrame.from_dict(rows, orient="index", columns=list(tables))


def matrix_markdown(table: pd.DataFrame) -> str:
    """:func:`matrix`'s table in Markdown, with each finding's statement."""
    statements = {str(f.number): f.statement for f in FINDINGS}
    head = ["#", "finding", *map(str, table.columns)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, row in table.iterrows():
        cells = [str(key), statements.get(str(key), ""), *map(str, row)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
