"""The paper preset's change, before and after: the fidelity verdicts of the paper study with
MaxVarMaxMean on the variance of ``f`` (before) and of ``y`` (after, the preset).

``variance`` changes no other variant's runs (a constant added to every candidate's
variance changes no argmax; the sensitivity study's ``default`` and ``y-var`` run files
are identical but for MaxVarMaxMean's), so "before" is the preset's study with
MaxVarMaxMean's runs taken from a study of that variant alone at ``variance: f``::

    adaptsamp run configs/paper.yaml --out results/paper --jobs 2
    adaptsamp run configs/paper_n2.yaml --out results/paper_n2 --jobs 2
    adaptsamp run configs/paper.yaml --set acquisition.variance=f \
        --set "sweep.variants=[MaxVarMaxMean]" --out results/paper_before_mvmm
    adaptsamp run configs/paper_n2.yaml --set acquisition.variance=f \
        --set "sweep.variants=[MaxVarMaxMean]" --out results/paper_n2_before_mvmm
    python benchmarks/fidelity/preset_change.py --results results
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from adaptsamp.fidelity.findings import (
    StudyTables,
    evaluate,
    evaluate_tables,
    matrix,
    matrix_markdown,
)
from adaptsamp.study import load_results

KEY = ["scenario", "variant", "source_x", "source_y", "trial"]
CHANGED = "MaxVarMaxMean"


def before(after: Path, changed: Path, exponent: float) -> StudyTables:
    """``after``'s runs in study order, each of :data:`CHANGED` replaced by ``changed``'s."""
    steps, other = load_results(after).steps, load_results(changed).steps
    runs = dict(tuple(other.groupby(KEY, sort=False)))
    parts = [runs[key] if key[1] == CHANGED else run for key, run in steps.groupby(KEY, sort=False)]
    return StudyTables.from_steps(pd.concat(parts, ignore_index=True), exponent=exponent)


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", type=Path, default=Path("results"))
    r = p.parse_args(argv).results
    tables = {
        "before (variance f)": evaluate_tables(
            before(r / "paper", r / "paper_before_mvmm", 3.0),
            before(r / "paper_n2", r / "paper_n2_before_mvmm", 2.0),
        ),
        "after (the preset, variance y)": evaluate(
            load_results(r / "paper"), load_results(r / "paper_n2")
        ),
    }
    print(matrix_markdown(matrix(tables)), end="")


if __name__ == "__main__":
    main()
