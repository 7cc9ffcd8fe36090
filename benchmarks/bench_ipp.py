"""The adaptive-IPP benchmark: planners against path budgets on random Gaussian bumps.

Every episode is one run of ``configs/ipp_benchmark.yaml`` (one robot on the unit
square planning a path from (0, 0) to (1, 1), measuring every 0.2 m, over a
``bumps`` field) at one path budget, bump instance, planner and seed, run by the
engine (``adaptsamp.runs.simulate``) in a pool of worker processes (the study's
``process`` executor). Its figures are the task's metric at the end of the run --
the posterior variance summed over the area of interest of the 30 x 30 grid
(``adaptsamp.metrics.interest_trace``: mean + std >= 0.4) -- the RMSE on the grid,
the path's length, whether the robot reached the end, and the seconds spent in the
planner::

    python benchmarks/bench_ipp.py --out DIR [--budgets 6 8 10 12] [--planners ...]
        [--instances 30] [--seeds 3] [--jobs 2] [--set planning.replan=measurement]

writes ``DIR/ipp_results.csv`` (one row per episode: ``planner, budget, instance,
seed, cov_trace, rmse, path_length, reached_end, planning_s``), prints the table of
planners x budgets (mean ± std of the metric, mean planning seconds), and draws
``DIR/ipp_cov_trace.png`` (the metric against the budget, one line per planner)
and ``DIR/ipp_map_<planner>.png`` (each planner's path on one instance, the largest
budget, over the field).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from concurrent.futures import as_completed
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
import yaml

from adaptsamp.fields import FIELDS
from adaptsamp.metrics import interest_trace
from adaptsamp.planners import PLANNERS
from adaptsamp.registry import Component
from adaptsamp.runs import RunSpec
from adaptsamp.runs.assemble import simulate
from adaptsamp.study import expand, load_study
from adaptsamp.study.executors import process_pool

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "ipp_benchmark.yaml"
COLUMNS = [
    "planner",
    "budget",
    "instance",
    "seed",
    "cov_trace",
    "rmse",
    "path_length",
    "reached_end",
    "planning_s",
]


# Episodes ----------------------------------------------------------------------
def planner_spec(text: str) -> Component | None:
    """A planner as ``--planners`` gives it: a name, or a YAML mapping with ``name``."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if isinstance(value, str):
        return Component(value)
    if isinstance(value, dict) and isinstance(value.get("name"), str):
        options = {k: v for k, v in value.items() if k not in ("name", "label")}
        return Component(value["name"], options, value.get("label"))
    return None


def episodes(
    config: Path,
    budgets: Sequence[float],
    planners: Sequence[Any],
    instances: int,
    seeds: int,
    settings: Sequence[str] = (),
) -> list[tuple[dict[str, Any], RunSpec]]:
    """Every episode's key (budget, instance, seed) and run, through the config layer
    (``settings``: more ``KEY=VALUE`` overrides of the config, as ``adaptsamp run --set``)."""
    listed = json.dumps(list(planners))
    out = []
    for budget in budgets:
        for instance in range(instances):
            overrides = [
                f"planning.budget.distance_m={budget}",
                f"field.instance={instance}",
                f"sweep.planners={listed}",
                f"sweep.trials={seeds}",
                *settings,
            ]
            for spec in expand(load_study(config, overrides)):
                key = {"budget": budget, "instance": instance, "seed": spec.trial}
                out.append((key, spec))
    return out


def episode(spec: RunSpec) -> dict[str, Any]:
    """One episode, in a worker: its figures and the points it measured at."""
    record = simulate(spec)
    final = record.maps[-1]
    mean = torch.as_tensor(final.mean, dtype=torch.float64)
    variance = torch.as_tensor(final.variance, dtype=torch.float64)
    planning = record.planning
    return {
        "planner": spec.planning.planner.title if spec.planning is not None else "none",
        "cov_trace": interest_trace(mean, variance),
        "rmse": record.rows[-1].rmse,
        "path_length": float(planning["path_length"]),
        "reached_end": bool(planning["reached_end"]),
        "planning_s": float(planning["planning_s"]),
        "path": [(r.x, r.y) for r in record.rows],
    }


def run_all(
    work: list[tuple[dict[str, Any], RunSpec]], jobs: int
) -> tuple[pd.DataFrame, dict[tuple[Any, ...], list[tuple[float, float]]]]:
    """Every episode over ``jobs`` processes: the table (in the episodes' order) and each
    episode's measured points by (planner, budget, instance, seed)."""
    rows: dict[int, dict[str, Any]] = {}
    paths: dict[tuple[Any, ...], list[tuple[float, float]]] = {}
    start = time.perf_counter()
    with process_pool(jobs, None) as pool:
        futures = {pool.submit(episode, spec): i for i, (_, spec) in enumerate(work)}
        for done, future in enumerate(as_completed(futures), 1):
            i = futures[future]
            key = work[i][0]
            try:
                result = future.result()
            except Exception as err:  # one failed episode is reported, the rest go on
                print(f"episode {key} failed: {type(err).__name__}: {err}", file=sys.stderr)
                continue
            path = result.pop("path")
            rows[i] = {**key, **result}
            paths[(result["planner"], key["budget"], key["instance"], key["seed"])] = path
            elapsed = time.perf_counter() - start
            print(
                f"  {done}/{len(work)}: {result['planner']}, budget {key['budget']:g}, instance "
                f"{key['instance']}, seed {key['seed']}: cov trace {result['cov_trace']:.2f} "
                f"({elapsed:.0f} s)",
                file=sys.stderr,
            )
    table = pd.DataFrame([rows[i] for i in sorted(rows)], columns=COLUMNS)
    return table, paths


# The table and the figures ---------------------------------------------------------
def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Planners x budgets: mean, std and count of the metric, mean planning seconds, the
    share of episodes that reached the end."""
    grouped = table.groupby(["planner", "budget"], sort=False)
    return grouped.agg(
        cov_mean=("cov_trace", "mean"),
        cov_std=("cov_trace", "std"),
        episodes=("cov_trace", "size"),
        rmse=("rmse", "mean"),
        planning_s=("planning_s", "mean"),
        reached=("reached_end", "mean"),
    ).reset_index()


def print_table(stats: pd.DataFrame, planners: Sequence[str], budgets: Sequence[float]) -> None:
    """The metric (mean ± std) and the mean planning seconds per episode, planners x budgets."""
    width = 26
    first = max([len("planner"), *[len(p) for p in planners]]) + 2
    print("cov trace over the area of interest, mean ± std (planning s per episode)")
    print("planner".ljust(first) + "".join(f"budget {b:g}".ljust(width) for b in budgets))
    for planner in planners:
        cells = []
        for budget in budgets:
            row = stats[(stats.planner == planner) & (stats.budget == budget)]
            if row.empty:
                cells.append("-".ljust(width))
                continue
            r = row.iloc[0]
            std = 0.0 if math.isnan(r.cov_std) else r.cov_std
            cells.append(f"{r.cov_mean:.2f} ± {std:.2f} ({r.planning_s:.1f} s)".ljust(width))
        print(planner.ljust(first) + "".join(cells))
    print(f"episodes per cell: {int(stats.episodes.min())} to {int(stats.episodes.max())}; "
          f"reached the end: {100 * stats.reached.mean():.0f} %")  # fmt: skip


def cov_figure(stats: pd.DataFrame, planners: Sequence[str], path: Path) -> None:
    """The metric against the budget, one line per planner (band: ± one std)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for planner in planners:
        s = stats[stats.planner == planner].sort_values("budget")
        if s.empty:
            continue
        std = s.cov_std.fillna(0.0)
        ax.plot(s.budget, s.cov_mean, marker="o", label=planner)
        ax.fill_between(s.budget, s.cov_mean - std, s.cov_mean + std, alpha=0.2)
    ax.set_xlabel("path budget (m)")
    ax.set_ylabel("trace of the posterior covariance\nover the area of interest")
    ax.set_title("Adaptive IPP on Gaussian bumps")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def map_figure(
    planner: str,
    points: list[tuple[float, float]],
    instance: int,
    budget: float,
    cov: float,
    path: Path,
) -> None:
    """``planner``'s measured points over the true field of ``instance``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bounds = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=torch.float64)
    field = FIELDS.build({"name": "bumps", "instance": instance}, bounds=bounds)
    side = torch.linspace(0.0, 1.0, 121, dtype=torch.float64)
    gy, gx = torch.meshgrid(side, side, indexing="ij")
    values = field.evaluate_true(torch.stack([gx, gy], dim=-1)).numpy()
    xy = np.asarray(points)
    fig, ax = plt.subplots(figsize=(5, 4.6))
    image = ax.imshow(values, origin="lower", extent=(0, 1, 0, 1), cmap="viridis")
    ax.contour(side.numpy(), side.numpy(), values, levels=[0.4], colors="white", linewidths=0.8)
    ax.plot(xy[:, 0], xy[:, 1], "-o", color="tab:red", markersize=2.5, linewidth=1.2)
    ax.plot([0.0], [0.0], "s", color="white", markersize=7, label="start")
    ax.plot([1.0], [1.0], "*", color="white", markersize=11, label="end")
    ax.set_title(
        f"{planner}: instance {instance}, budget {budget:g} m, cov trace {cov:.2f}", fontsize=10
    )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.legend(loc="lower right", fontsize=8)
    fig.colorbar(image, ax=ax, fraction=0.046, label="field (contour: 0.4)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, required=True, help="directory of the table and figures")
    p.add_argument("--budgets", type=float, nargs="+", default=[6.0, 8.0, 10.0, 12.0])
    p.add_argument(
        "--planners",
        nargs="+",
        default=None,
        help="planners, each a name or a YAML mapping ('{name: lookahead, depth: 3}'; "
        "default: every registered one with its defaults)",
    )
    p.add_argument("--instances", type=int, default=30, help="bump instances 0 to N - 1")
    p.add_argument("--seeds", type=int, default=3, help="seeds (trials) per instance")
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument("--config", type=Path, default=CONFIG, help="the task's study config")
    p.add_argument("--map-instance", type=int, default=0, help="the instance of the map figures")
    p.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key, as adaptsamp run --set (e.g. planning.replan=measurement)",
    )
    args = p.parse_args(argv)
    given = args.planners or PLANNERS.names()
    specs = [planner_spec(text) for text in given]
    bad = [s is None or s.name not in PLANNERS for s in specs]
    unknown = [text for text, wrong in zip(given, bad, strict=True) if wrong]
    if unknown:
        known = ", ".join(PLANNERS.names())
        p.error(f"unknown planner(s) {', '.join(unknown)}; known: {known}")
    try:  # the planners as the runs name them (their default options left out)
        named = [PLANNERS.component(spec) for spec in specs if spec is not None]
    except ValueError as err:  # bad options (pydantic's errors are ValueErrors)
        p.error(f"--planners: {err}")
    planners = [spec.title for spec in named]
    if not 0 <= args.map_instance < args.instances:
        p.error(f"--map-instance must be one of the instances 0 to {args.instances - 1}")
    args.out.mkdir(parents=True, exist_ok=True)

    listed = [spec.to_config() for spec in named]
    work = episodes(args.config, args.budgets, listed, args.instances, args.seeds, args.settings)
    print(f"{len(work)} episodes over {args.jobs} processes", file=sys.stderr)
    table, paths = run_all(work, args.jobs)
    table.to_csv(args.out / "ipp_results.csv", index=False)
    stats = summary(table)
    print_table(stats, planners, args.budgets)
    cov_figure(stats, planners, args.out / "ipp_cov_trace.png")
    budget = max(args.budgets)
    for planner in planners:
        key = (planner, budget, args.map_instance, 0)
        if key not in paths:
            continue
        row = table[
            (table.planner == planner)
            & (table.budget == budget)
            & (table.instance == args.map_instance)
            & (table.seed == 0)
        ].iloc[0]
        name = "".join(c if c.isalnum() or c in "-_." else "_" for c in planner)
        map_figure(
            planner, paths[key], args.map_instance, budget, row.cov_trace,
            args.out / f"ipp_map_{name}.png",
        )  # fmt: skip
    print(f"wrote {args.out / 'ipp_results.csv'} and the figures", file=sys.stderr)


if __name__ == "__main__":
    main()
