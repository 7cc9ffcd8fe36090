"""What a robot's request costs in each partition: Voronoi cells against weighted ones.

A dynamic partition answers every request of a DVP run: the asking robot's
allowed candidates (labels) from the team's current positions. The weighted
Voronoi partition of plugin adaptsamp-robots first solves its power weights
(damped Newton on the cells' areas) for those positions; this measures that
cost per request on random layouts of a three-robot team at three speeds,
against the core's Voronoi partition in the same run, and the wall time of a
whole DVP run with each (one thread)::

    python benchmarks/bench_partitions.py [--layouts 200] [--repeats 5] [--battery-s 500]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import torch

from adaptsamp.partition import PARTITIONS
from adaptsamp.registry import Component
from adaptsamp.robots import UGVS
from adaptsamp.study import execute, expand, parse_study
from adaptsamp.workspace import Workspace

SPEEDS = [0.5, 0.8, 1.2]


def team():
    """The study's three UGVs at three speeds."""
    return [
        replace(r, motion=Component("straight_line", {"speed": s}))
        for r, s in zip(UGVS, SPEEDS, strict=True)
    ]


def per_request(name: str, layouts: torch.Tensor, candidates: torch.Tensor) -> list[float]:
    """Seconds of one request (labels from fresh positions) for each layout."""
    workspace = Workspace()
    partition = PARTITIONS.build(name, bounds=workspace.bounds, team=team())
    seconds = []
    for positions in layouts:
        start = time.perf_counter()
        partition.labels(positions, candidates)
        seconds.append(time.perf_counter() - start)
    return seconds


def run_seconds(partition: str, battery_s: float, repeats: int) -> list[float]:
    """Wall seconds of a DVP run (MaxVar) with ``partition``, ``repeats`` times."""
    study = parse_study(
        {
            "scenarios": {
                "DVP": {
                    "team": {"speed": SPEEDS, "battery_s": battery_s},
                    "partition": partition,
                }
            },
            "sweep": {"scenarios": ["DVP"], "variants": ["MaxVar"], "sources": [[4, 7]]},
        }
    )
    (spec,) = expand(study)
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        execute(spec)
        seconds.append(time.perf_counter() - start)
    return seconds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layouts", type=int, default=200, help="random team layouts per partition")
    p.add_argument("--repeats", type=int, default=5, help="DVP runs per partition")
    p.add_argument("--battery-s", type=float, default=500.0, help="each robot's battery, s")
    args = p.parse_args()
    if "weighted_voronoi" not in PARTITIONS:
        raise SystemExit("needs plugin adaptsamp-robots: pip install plugins/adaptsamp-robots")
    torch.set_num_threads(1)
    generator = torch.Generator().manual_seed(0)
    size = torch.tensor([9.0, 14.0], dtype=torch.float64)
    layouts = torch.rand(args.layouts, 3, 2, generator=generator, dtype=torch.float64) * size
    candidates = Workspace().candidates()
    print(f"== Per request ({args.layouts} random layouts of 3 robots, median ms)")
    medians = {}
    for name in ("voronoi", "weighted_voronoi"):
        per_request(name, layouts[:5], candidates)  # warm-up
        medians[name] = statistics.median(per_request(name, layouts, candidates)) * 1e3
        print(f"{name:>18}: {medians[name]:.3f} ms")
    print(f"{'ratio':>18}: {medians['weighted_voronoi'] / medians['voronoi']:.1f}x")
    print(f"\n== A DVP run (MaxVar, battery {args.battery_s:g} s, {args.repeats} runs, median s)")
    runs = {}
    for name in ("voronoi", "weighted_voronoi"):
        runs[name] = statistics.median(run_seconds(name, args.battery_s, args.repeats))
        print(f"{name:>18}: {runs[name]:.2f} s")
    print(f"{'ratio':>18}: {runs['weighted_voronoi'] / runs['voronoi']:.2f}x")


if __name__ == "__main__":
    main()
