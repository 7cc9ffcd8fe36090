"""The findings table: one row per finding on a real study, and each rule's verdict on
hand-made run tables (built row by row, then summarised exactly as a study is)."""

from __future__ import annotations

import math
import shutil
from typing import Any

import numpy as np
import pandas as pd
import pytest

from adaptsamp.cli import main
from adaptsamp.fidelity.findings import (
    ALPHA_ORDER,
    FAILS,
    FINDINGS,
    HOLDS,
    NOT_APPLICABLE,
    StudyTables,
    evaluate,
    evaluate_tables,
    repeat_share,
    settling_time,
    to_markdown,
)
from adaptsamp.study import ConfigError, StudyResults

MIDDLE, CORNER = (4.0, 7.0), (0.0, 14.0)


def run_rows(
    scenario: str,
    variant: str,
    samples: int = 40,
    rmse: float = 2.0,
    variance: float = 1.0,
    distance: float = 100.0,
    *,
    source: tuple[float, float] = MIDDLE,
    trial: int = 0,
    localized: bool = True,
    settle_s: float | None = None,
    end_s: float = 400.0,
    repeat: bool = False,
) -> list[dict[str, Any]]:
    """One run's rows: its variance falls linearly from 50 to ``variance`` until
    ``settle_s`` (default: the end) and stays there; the last row carries the finals."""
    times = np.linspace(end_s / samples, end_s, samples)
    settle = end_s if settle_s is None else settle_s
    curve = np.where(times < settle, 50.0 + (variance - 50.0) * times / settle, variance)
    rows = []
    for i in range(samples):
        x, y = (9.0, 9.0) if repeat and i >= 5 else (float(i % 10), float(i // 10))
        rows.append(
            {
                "run_id": f"{scenario}-{variant}-{source}-{trial}",
                "scenario": scenario,
                "variant": variant,
                "source_x": source[0],
                "source_y": source[1],
                "trial": trial,
                "sample": i + 1,
                "time_s": float(times[i]),
                "x": x,
                "y": y,
                "rmse": rmse,
                "variance": float(curve[i]),
                "distance": distance * (i + 1) / samples,
                "localized": localized,
                "phase": "opening" if i < 5 else "adaptive",
            }
        )
    return rows


def tables(*runs: list[dict[str, Any]]) -> StudyTables:
    return StudyTables.from_steps(pd.DataFrame([r for run in runs for r in run]))


def verdict(number: int, t: StudyTables, n2: StudyTables | None = None) -> str:
    return FINDINGS[number - 1].rule(t, n2).verdict


def alpha_family(scenario: str, **changes: dict[str, Any]) -> list[list[dict[str, Any]]]:
    """The five alpha variants, ordered as the study found them, and MaxVarMaxMean."""
    base = {
        "MaxMean": dict(samples=60, rmse=4.0, variance=3.0, distance=50.0, repeat=True),
        "Alpha0.75": dict(samples=55, rmse=3.0, variance=2.0, distance=100.0),
        "Alpha0.5": dict(samples=50, rmse=2.5, variance=1.5, distance=200.0),
        "Alpha0.25": dict(samples=45, rmse=2.0, variance=1.0, distance=300.0),
        "MaxVar": dict(samples=30, rmse=1.5, variance=0.5, distance=500.0),
        "MaxVarMaxMean": dict(samples=40, rmse=1.8, variance=0.8, distance=400.0),
    }
    return [run_rows(scenario, v, **{**kw, **changes.get(v, {})}) for v, kw in base.items()]


# On a real study ----------------------------------------------------------------
@pytest.mark.slow
def test_table_of_a_real_study_has_one_row_per_finding(reference: StudyResults) -> None:
    table = evaluate(reference)
    assert list(table["finding"]) == list(range(1, 10))
    assert set(table["verdict"]) <= {HOLDS, FAILS, NOT_APPLICABLE}
    by = dict(zip(table["finding"], table["verdict"], strict=True))
    # MaxMean, MaxVar and the baseline only: no alpha sweep, no switching variant, no n = 2.
    assert by[3] == by[4] == by[9] == NOT_APPLICABLE
    assert NOT_APPLICABLE not in {by[n] for n in (1, 2, 5, 6, 7, 8)}
    assert all(table["figures"].str.len() > 0)


def test_cli_prints_and_writes_the_table(reference: StudyResults, tmp_path, capsys) -> None:
    out = tmp_path / "fidelity.md"
    assert main(["fidelity", str(reference.out), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert out.read_text() == printed
    rows = [line for line in printed.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) == 1 + len(FINDINGS)  # header + nine findings
    assert "| 9 |" in printed and NOT_APPLICABLE in printed


@pytest.mark.parametrize(
    "args, message",
    [
        (["{missing}"], "no manifest.json here"),
        (["{study}", "--out", "{tmp}"], "is a directory"),
        (["{study}", "--out", "{tmp}/no/such/t.md"], "does not exist"),
        (["{study}", "--n2", "{study}"], "the same as DIR's"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(
    reference: StudyResults, tmp_path, capsys, args: list[str], message: str
) -> None:
    paths = {"missing": tmp_path / "nothing", "study": reference.out, "tmp": tmp_path}
    argv = ["fidelity", *(a.format(**paths) for a in args)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0]
    assert not list(tmp_path.glob("**/*.md"))


def test_cli_sets_several_studies_side_by_side(reference: StudyResults, tmp_path, capsys):
    other = tmp_path / "again"
    shutil.copytree(reference.out, other)
    out = tmp_path / "matrix.md"
    argv = ["fidelity", str(reference.out), str(other), "--labels", "a", "b", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert out.read_text() == printed
    lines = printed.splitlines()
    assert lines[0] == "| # | finding | a | b |"
    rows = [line.split(" | ") for line in lines[2:]]
    assert [r[0].strip("| ") for r in rows] == [*map(str, range(1, 10)), "holds"]
    single = evaluate(reference)
    for row, (_, finding) in zip(rows, single.iterrows(), strict=False):
        mark = {HOLDS: "yes", FAILS: "no", NOT_APPLICABLE: "n/a"}[finding["verdict"]]
        assert row[2] == row[3].rstrip(" |") == f"{mark} {finding['checks']}"
    held = str(int((single["verdict"] == HOLDS).sum()))
    assert rows[-1][2:] == [held, held + " |"]
    # Without labels the columns are the directories' names.
    assert main(["fidelity", str(reference.out), str(other)]) == 0
    assert f"| {reference.out.name} | again |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, message",
    [
        (["{study}", "{again}", "--n2", "{study}"], "--n2: 1 directories for 2 studies"),
        (["{study}", "{again}", "--labels", "x"], "--labels: 1 labels for 2 study directories"),
        (["{study}", "{again}", "--labels", "x", "x"], "--labels: 'x' names two studies"),
        (["{study}", "{study}"], "names two studies"),
    ],
)
def test_cli_bad_matrix_input_exits_2_with_one_line(
    reference: StudyResults, tmp_path, capsys, args: list[str], message: str
) -> None:
    paths = {"study": reference.out, "again": tmp_path / "again"}
    shutil.copytree(reference.out, paths["again"])
    assert main(["fidelity", *(a.format(**paths) for a in args)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0]


def test_a_study_without_complete_runs_is_refused(reference: StudyResults) -> None:
    empty = StudyResults(
        reference.out,
        reference.manifest,
        pd.DataFrame(),
        reference.summary.iloc[:0],
        reference.localization.iloc[:0],
    )
    with pytest.raises(ConfigError, match="no complete run"):
        evaluate(empty)


# Each rule on hand-made tables -----------------------------------------------------
def test_finding_1_maxvar_extremes_in_every_scenario() -> None:
    assert verdict(1, tables(*alpha_family("HT"), *alpha_family("RW"))) == HOLDS
    further = alpha_family("RW", **{"Alpha0.25": {"distance": 600.0}})
    assert verdict(1, tables(*alpha_family("HT"), *further)) == FAILS
    assert verdict(1, tables(run_rows("HT", "MaxMean"))) == NOT_APPLICABLE


def test_finding_2_maxmean_worst_needs_a_strictly_worse_localisation() -> None:
    runs = alpha_family("RW")
    runs[0] = run_rows("RW", "MaxMean", 60, 4.0, 3.0, 50.0, localized=False, repeat=True)
    assert verdict(2, tables(*runs)) == HOLDS
    # Every variant localises every run (this project's result): not "worst".
    assert verdict(2, tables(*alpha_family("RW"))) == FAILS
    # Worse at localising but not repeating itself.
    runs[0] = run_rows("RW", "MaxMean", 60, 4.0, 3.0, 50.0, localized=False)
    assert verdict(2, tables(*runs)) == FAILS


def test_finding_3_alpha_order_is_strict_in_every_scenario() -> None:
    assert verdict(3, tables(*alpha_family("HT"), *alpha_family("DVP"))) == HOLDS
    # HT's collapse: four variants with the same runs.
    same = dict(samples=60, distance=82.0)
    collapsed = alpha_family("HT", **{v: same for v in ALPHA_ORDER[:4]})
    result = FINDINGS[2].rule(tables(*collapsed, *alpha_family("DVP")), None)
    assert (result.verdict, result.passed, result.checked) == (FAILS, 2, 4)
    fewer = [r for r in alpha_family("HT") if r[0]["variant"] != "Alpha0.5"]
    assert verdict(3, tables(*fewer)) == NOT_APPLICABLE


def test_finding_4_switching_distance_between_alpha025_and_maxvar_in_ht() -> None:
    assert verdict(4, tables(*alpha_family("HT"))) == HOLDS
    switched_early = alpha_family("HT", MaxVarMaxMean={"distance": 300.0})
    assert verdict(4, tables(*switched_early)) == FAILS
    # Its distance lies between, but it did not start where MaxVar did: no exploring first.
    exploited_first = alpha_family("HT", MaxVarMaxMean={"repeat": True})
    assert verdict(4, tables(*exploited_first)) == FAILS
    assert verdict(4, tables(*alpha_family("RW"))) == NOT_APPLICABLE


def test_finding_5_dvp_shorter_fvp_better_and_faster() -> None:
    fvp = [run_rows("FVP", v, 40, 2.0, 0.5, 300.0, settle_s=150.0) for v in ("MaxMean", "MaxVar")]
    dvp = [run_rows("DVP", v, 40, 2.0, 0.8, 200.0) for v in ("MaxMean", "MaxVar")]
    assert verdict(5, tables(*fvp, *dvp)) == HOLDS
    dvp[1] = run_rows("DVP", "MaxVar", 40, 2.0, 0.8, 350.0)  # this project's DVP
    assert verdict(5, tables(*fvp, *dvp)) == FAILS
    slow = [run_rows("FVP", v, 40, 2.0, 0.5, 300.0) for v in ("MaxMean", "MaxVar")]
    fast = [run_rows("DVP", v, 40, 2.0, 0.8, 200.0, settle_s=100.0) for v in ("MaxMean", "MaxVar")]
    assert verdict(5, tables(*slow, *fast)) == FAILS
    assert verdict(5, tables(*fvp)) == NOT_APPLICABLE


def test_finding_6_teams_localise_more_runs_at_25_samples() -> None:
    one = [run_rows("RW", "MaxVar", localized=False, trial=t) for t in range(2)]
    team = [run_rows("FVP", "MaxVar", trial=t, localized=t == 0) for t in range(2)]
    assert verdict(6, tables(*one, *team)) == HOLDS
    assert verdict(6, tables(*one, *[run_rows("FVP", "MaxVar", localized=False)])) == FAILS
    assert verdict(6, tables(*one)) == NOT_APPLICABLE


def test_finding_7_baselines() -> None:
    ht = [*alpha_family("HT"), run_rows("HT", "baseline", 20, 3.0, 5.0, 60.0)]
    rw = [
        *(run_rows("RW", v, 40, 2.0, 1.0, 100.0, settle_s=100.0) for v in ("MaxMean", "MaxVar")),
        run_rows("RW", "baseline", 40, 2.0, 2.0, 100.0),
    ]
    assert verdict(7, tables(*ht, *rw)) == HOLDS
    rw[-1] = run_rows("RW", "baseline", 40, 2.0, 2.0, 100.0, settle_s=50.0)
    assert verdict(7, tables(*ht, *rw)) == FAILS
    ht[-1] = run_rows("HT", "baseline", 20, 3.0, 0.1, 60.0)  # ends with the best variance
    assert verdict(7, tables(*ht)) == FAILS
    assert verdict(7, tables(*alpha_family("HT"))) == NOT_APPLICABLE


def test_finding_8_corners_hurt_high_alpha_only() -> None:
    def runs(corner_ok: dict[str, bool]) -> StudyTables:
        out = []
        for v, ok in corner_ok.items():
            out.append(run_rows("RW", v, source=MIDDLE))
            out.append(run_rows("RW", v, source=CORNER, localized=ok))
        return tables(*out)

    study = {"MaxMean": False, "Alpha0.75": False, "Alpha0.25": True, "MaxVar": True}
    assert verdict(8, runs(study)) == HOLDS
    assert verdict(8, runs({**study, "MaxVar": False})) == FAILS
    assert verdict(8, runs({**study, "MaxMean": True})) == FAILS
    middle_only = tables(*(run_rows("RW", v) for v in study))
    assert verdict(8, middle_only) == NOT_APPLICABLE


def test_finding_9_lower_exponent_better_and_orderings_kept() -> None:
    n3 = tables(*alpha_family("HT"), *alpha_family("RW"))
    better = {v: {"rmse": 1.0, "variance": 0.4} for v in (*ALPHA_ORDER, "MaxVarMaxMean")}
    better["MaxMean"] = {"rmse": 3.0, "variance": 2.0}
    n2 = tables(*alpha_family("HT", **better), *alpha_family("RW", **better))
    assert verdict(9, n3, n2) == HOLDS
    worse = {**better, "MaxVar": {"rmse": 9.0, "variance": 0.1}}
    assert verdict(9, n3, tables(*alpha_family("HT", **worse))) == FAILS
    # Better maps, but MaxVar no longer the lowest variance: an ordering is lost.
    lost = {**better, "Alpha0.25": {"rmse": 1.0, "variance": 0.05}}
    assert verdict(9, n3, tables(*alpha_family("HT", **lost))) == FAILS
    assert verdict(9, n3) == NOT_APPLICABLE


# Measures ----------------------------------------------------------------------------
def test_settling_time_is_when_the_curve_stays_near_its_end() -> None:
    late = pd.DataFrame(run_rows("RW", "baseline", 40, variance=1.0, end_s=400.0))
    early = pd.DataFrame(run_rows("RW", "MaxVar", 40, variance=1.0, settle_s=100.0))
    assert settling_time(early) < 110.0 < 350.0 < settling_time(late) <= 400.0


def test_repeat_share_counts_adaptive_samples_at_visited_points() -> None:
    assert repeat_share(pd.DataFrame(run_rows("RW", "MaxMean", 40, repeat=True))) == pytest.approx(
        34 / 35
    )
    assert repeat_share(pd.DataFrame(run_rows("RW", "MaxVar", 40))) == 0.0
    assert math.isnan(repeat_share(pd.DataFrame(run_rows("RW", "MaxVar", 5))))


def test_markdown_has_a_row_per_finding_and_escapes_pipes() -> None:
    table = evaluate_tables(tables(*alpha_family("HT")))
    text = to_markdown(table)
    assert text.count("\n") == 2 + len(FINDINGS)
    assert "| 3 | Distance rises" in text
