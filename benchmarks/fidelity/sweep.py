"""Sensitivity sweep: run the study under each open modelling choice, test the nine findings.

For every choice of :mod:`choices` (GP map, engine patch, config overrides)
this runs the study of ``configs/paper.yaml`` -- reduced to ``--trials``
trials -- and, with ``--n2``, its n = 2 repeat of ``configs/paper_n2.yaml``,
one run at a time in this process (one torch / BLAS thread: the runs are
bit-for-bit those of ``adaptsamp run --jobs 1`` for the choices that are
config keys). Each choice's sample tables go to ``OUT/<choice>/``; a rerun
reuses them. Then it prints and writes ``OUT/fidelity.md``: the verdict of
every finding under every choice, and the figures behind the three failing
ones.

Run from the repository root::

    python benchmarks/fidelity/sweep.py --trials 2 --n2 --out results/fidelity
    python benchmarks/fidelity/sweep.py --choices today y-var --trials 1
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd
import torch
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))

from choices import CHOICES, Choice  # noqa: E402

from adaptsamp.study import build, expand, load_study  # noqa: E402
from adaptsamp.study.findings import (  # noqa: E402
    FINDINGS,
    HOLDS,
    NOT_APPLICABLE,
    StudyTables,
    evaluate_tables,
    to_markdown,
)
from adaptsamp.study.runs import RunSpec  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MAIN, REPEAT = ROOT / "configs" / "paper.yaml", ROOT / "configs" / "paper_n2.yaml"
MARK = {HOLDS: "yes", NOT_APPLICABLE: "n/a"}


def run_one(spec: RunSpec, choice: Choice) -> pd.DataFrame:
    """One run of ``spec`` under ``choice``, on one thread."""
    torch.set_num_threads(1)
    with threadpool_limits(1):
        sim = build(spec, choice.map_factory)
        for patch in choice.patches:
            patch(sim)
        record = sim.run()
    record.info = spec.info()
    return record.to_frame()


def run_study(
    config: Path, choice: Choice, trials: int, out: Path, overrides: Sequence[str] = ()
) -> pd.DataFrame:
    """Every run of ``config`` under ``choice``; cached in ``out``."""
    if out.exists():
        return pd.read_parquet(out)
    study = load_study(config, [f"sweep.trials={trials}", *overrides, *choice.overrides])
    start = time.perf_counter()
    frames = [run_one(spec, choice) for spec in expand(study)]
    steps = pd.concat(frames, ignore_index=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    steps.to_parquet(tmp)
    tmp.rename(out)
    seconds = time.perf_counter() - start
    print(f"  {choice.name}: {config.name} {len(frames)} runs in {seconds:.0f} s", file=sys.stderr)
    return steps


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
    adaptive = [v for v in alpha]
    return {
        "HT distance (MaxMean .. MaxVar, MVMM) m": row(dist, "HT", alpha),
        "RW distance m": row(dist, "RW", alpha),
        "FVP / DVP distance, sum over adaptive m": " / ".join(
            f"{sum(dist.get((s, v), 0.0) for v in adaptive):.0f}" for s in ("FVP", "DVP")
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
    p.add_argument("--trials", type=int, default=2, help="trials per source (paper: 5)")
    p.add_argument(
        "--n2",
        action="store_true",
        help="also run the n = 2 repeat (finding 9); a cached repeat is used either way",
    )
    p.add_argument("--out", type=Path, default=ROOT / "results" / "fidelity")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of both configs (as adaptsamp run --set; cached results are reused)",
    )
    args = p.parse_args(argv)
    if args.trials < 1:
        p.error("--trials must be >= 1")
    verdicts: dict[str, pd.DataFrame] = {}
    numbers: dict[str, dict[str, str]] = {}
    for name in args.choices:
        choice = CHOICES[name]
        steps = run_study(
            MAIN, choice, args.trials, args.out / name / "steps.parquet", args.overrides
        )
        n2 = None
        if args.n2 or (args.out / name / "steps_n2.parquet").exists():
            n2_steps = run_study(
                REPEAT, choice, args.trials, args.out / name / "steps_n2.parquet", args.overrides
            )
            n2 = StudyTables.from_steps(n2_steps, exponent=2.0)
        verdicts[name] = evaluate_tables(StudyTables.from_steps(steps, exponent=3.0), n2)
        (args.out / name / "table.md").write_text(to_markdown(verdicts[name]))
        numbers[name] = figures(steps)
    text = report(args, verdicts, numbers)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fidelity.md").write_text(text)
    print(text)


def report(
    args: argparse.Namespace, verdicts: dict[str, pd.DataFrame], numbers: dict[str, dict[str, str]]
) -> str:
    """The verdict matrix (findings x choices) and the figures per choice, in Markdown."""
    names = list(verdicts)
    lines = [f"trials per source: {args.trials}", ""]
    lines += ["| finding | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for f in FINDINGS:
        rows = [verdicts[n].loc[f.number - 1] for n in names]
        cells = [f"{MARK.get(r['verdict'], 'no')} {r['checks']}" for r in rows]
        lines.append(f"| {f.number} | " + " | ".join(cells) + " |")
    held = [str(sum(verdicts[n]["verdict"] == HOLDS)) for n in names]
    lines.append("| holds | " + " | ".join(held) + " |")
    lines += ["", "| figure | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for key in next(iter(numbers.values())):
        lines.append(f"| {key} | " + " | ".join(numbers[n][key] for n in names) + " |")
    lines += ["", "choices:"] + [f"- {n}: {CHOICES[n].what}" for n in names]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
