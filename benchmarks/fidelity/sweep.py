"""Sensitivity sweep: the study under each setting of the open modelling choices, and the
table of which of the reference study's nine findings hold under which.

For every choice of :mod:`choices` this runs ``configs/sensitivity.yaml`` (the
paper study at one trial per source, 140 runs) with the choice's config keys
on top -- a real study, ``adaptsamp run --jobs 1`` -- into ``OUT/n3/<choice>/``,
and with ``--n2`` its n = 2 repeat (HT and RW, 70 runs) into ``OUT/n2/<choice>/``.
A study directory that is already complete is reused (the runner resumes).
Then it prints and writes ``OUT/fidelity.md``: the verdict of every finding
under every choice (``adaptsamp fidelity OUT/n3/* --n2 OUT/n2/*`` prints the
same matrix) and the figures behind the findings that fail.

Run from the repository root::

    python benchmarks/fidelity/sweep.py --n2 --out results/sensitivity
    python benchmarks/fidelity/sweep.py --choices default y-var --set sweep.trials=2
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))

from choices import CHOICES  # noqa: E402

from adaptsamp import run_study  # noqa: E402
from adaptsamp.fidelity.findings import evaluate, matrix, matrix_markdown  # noqa: E402
from adaptsamp.study import StudyResults  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs" / "sensitivity.yaml"
#: The n = 2 repeat of the single-robot scenarios, on top of the same config.
REPEAT = ("field.path_loss_exponent=2", "sweep.scenarios=[HT, RW]")


def run(out: Path, overrides: Sequence[str]) -> StudyResults:
    """The study of :data:`CONFIG` with ``overrides`` in ``out``, one run at a time."""
    start = time.perf_counter()
    results = run_study(CONFIG, out, jobs=1, overrides=list(overrides), progress=False)
    if results.failed:
        raise SystemExit(f"{out}: {len(results.failed)} runs failed; see its manifest.json")
    runs = results.steps["run_id"].nunique()
    print(f"  {out.parent.name}/{out.name}: {runs} runs, {time.perf_counter() - start:.0f} s",
          file=sys.stderr)  # fmt: skip
    return results


def figures(steps: pd.DataFrame) -> dict[str, str]:
    """The numbers behind the failing findings, one cell each."""
    final = steps.groupby("run_id", sort=False).tail(1)
    by = final.groupby(["scenario", "variant"])
    dist, var, rmse = by["distance"].mean(), by["variance"].mean(), by["rmse"].mean()
    y_var = (final["variance"] + final["noise"]).groupby([final["scenario"], final["variant"]])
    acc = final.groupby(["scenario", "variant"])["localized"].mean() * 100

    def row(metric: pd.Series, scenario: str, variants: list[str]) -> str:
        return " / ".join(f"{metric.get((scenario, v), float('nan')):.0f}" for v in variants)

    alpha = ["MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25", "MaxVar", "MaxVarMaxMean"]
    return {
        "HT distance (MaxMean .. MaxVar, MVMM) m": row(dist, "HT", alpha),
        "RW distance m": row(dist, "RW", alpha),
        "FVP / DVP distance, sum over adaptive m": " / ".join(
            f"{sum(dist.get((s, v), 0.0) for v in alpha):.0f}" for s in ("FVP", "DVP")
        ),
        "MaxVar variance f / y (RW) dBm^2": f"{var.get(('RW', 'MaxVar'), float('nan')):.2f} / "
        f"{y_var.mean().get(('RW', 'MaxVar'), float('nan')):.2f}",
        "MaxVar RMSE (RW) dBm": f"{rmse.get(('RW', 'MaxVar'), float('nan')):.2f}",
        "MaxMean localised at last, HT/RW/FVP/DVP %": " / ".join(
            f"{acc.get((s, 'MaxMean'), float('nan')):.0f}" for s in ("HT", "RW", "FVP", "DVP")
        ),
        "lengthscale m (median)": f"{steps['lengthscale'].median():.2f}",
    }


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--choices", nargs="+", default=list(CHOICES), choices=list(CHOICES))
    p.add_argument("--n2", action="store_true", help="also run the n = 2 repeat (finding 9)")
    p.add_argument("--out", type=Path, default=ROOT / "results" / "sensitivity")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of every study (as adaptsamp run --set), e.g. sweep.trials=2",
    )
    args = p.parse_args(argv)
    tables: dict[str, pd.DataFrame] = {}
    numbers: dict[str, dict[str, str]] = {}
    start = time.perf_counter()
    for name in args.choices:
        keys = [*CHOICES[name].overrides, *args.overrides]
        results = run(args.out / "n3" / name, keys)
        n2 = run(args.out / "n2" / name, [*keys, *REPEAT]) if args.n2 else None
        tables[name] = evaluate(results, n2)
        numbers[name] = figures(results.steps)
    print(f"  all: {time.perf_counter() - start:.0f} s", file=sys.stderr)
    text = report(args, tables, numbers)
    (args.out / "fidelity.md").write_text(text)
    print(text, end="")


def report(
    args: argparse.Namespace, tables: dict[str, pd.DataFrame], numbers: dict[str, dict[str, str]]
) -> str:
    """The verdict matrix (findings x choices) and the figures per choice, in Markdown."""
    names = list(tables)
    settings = " ".join(f"--set {o}" for o in args.overrides) or "none"
    lines = [f"configs/sensitivity.yaml, extra settings: {settings}", ""]
    lines += matrix_markdown(matrix(tables)).splitlines()
    lines += ["", "| figure | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for key in next(iter(numbers.values())):
        lines.append(f"| {key} | " + " | ".join(numbers[n][key] for n in names) + " |")
    lines += ["", "choices:"]
    for n in names:
        keys = ", ".join(f"`{o}`" for o in CHOICES[n].overrides) or "none"
        lines.append(f"- {n}: {CHOICES[n].what} ({keys})")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
