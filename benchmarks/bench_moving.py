"""A drifting source: the spatio-temporal map against the static one on the same samples.

The baselines of ``configs/moving.yaml`` (the HT sweep and the RW random walk,
whose paths do not depend on the map) are run once each; the map of every
measurement they took, with its time, is then fitted at the end of the run by
the static BoTorch loop (backend ``botorch``) and by the spatio-temporal map
(backend ``spatiotemporal``, as the config sets it), and each is scored against
the field at the run's last time. With ``--adaptive`` each backend also runs
the config's adaptive variant itself (slow: a full refit at every sample).

    python benchmarks/bench_moving.py                     # the config's baselines
    python benchmarks/bench_moving.py --trials 3          # 3 trials of each
    python benchmarks/bench_moving.py --adaptive          # and MaxVar with each map
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import torch

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "moving.yaml"


def final_maps(spec: Any, frame: Any) -> dict[str, float]:
    """The end-of-run RMSE of the static and the spatio-temporal map on ``frame``'s samples."""
    from adaptsamp.fields import FIELDS
    from adaptsamp.models import BoTorchLoopMap
    from adaptsamp.runs import model_setup

    workspace = spec.workspace.grid()
    bounds, candidates = workspace.bounds, workspace.candidates()
    field = FIELDS.build(spec.field, bounds=bounds)
    settings, spatiotemporal = model_setup(spec.model)
    maps = {
        "static": BoTorchLoopMap(bounds, candidates, settings),
        "spatiotemporal": spatiotemporal(bounds=bounds, candidates=candidates, settings=settings),
    }
    rows = frame[frame["valid"]]
    end = float(frame["time_s"].iloc[-1])
    truth = field.at(end).evaluate_true(candidates)
    scores = {}
    for name, field_map in maps.items():
        for x, y, t, value in rows[["x", "y", "time_s", "value"]].itertuples(index=False):
            field_map.add_at(torch.tensor([x, y], dtype=torch.float64), float(value), float(t))
        if not field_map.refit():
            raise RuntimeError(f"the {name} map's fit failed")
        mean = field_map.predict().mean
        scores[name] = float((mean - truth).pow(2).mean().sqrt())
    timescale = getattr(maps["spatiotemporal"], "timescale", float("nan"))
    scores["timescale_s"] = float(timescale)
    scores["end_s"] = end
    return scores


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, default=CONFIG)
    p.add_argument("--trials", type=int, default=None, help="trials of each run (config's)")
    p.add_argument("--adaptive", action="store_true", help="also run MaxVar with each map")
    args = p.parse_args()

    from adaptsamp.config.loading import read_yaml
    from adaptsamp.models import backend_factory
    from adaptsamp.registry import Component
    from adaptsamp.study import execute, expand, parse_study

    data = read_yaml(args.config)
    if args.trials is not None:
        data["sweep"]["trials"] = args.trials
    specs = expand(parse_study(data))
    baselines = [s for s in specs if s.variant.title == "baseline"]
    print(f"== {args.config.name}: the map at the end of each baseline run, on its samples")
    print(
        f"{'run':28s} {'n':>4s} {'end s':>6s} {'static':>8s} {'spatiotemp':>10s} {'gain':>6s}"
        f" {'tau s':>8s}"
    )
    by_scenario: dict[str, list[dict[str, float]]] = {}
    for spec in baselines:
        # A baseline's path and measurements do not depend on its map: take them fast.
        frame = execute(spec, map_factory=backend_factory("fast"))
        s = final_maps(spec, frame)
        s["gain"] = 1 - s["spatiotemporal"] / s["static"]
        by_scenario.setdefault(spec.scenario, []).append(s)
        name = f"{spec.scenario} src {spec.source} t{spec.trial}"
        print(
            f"{name:28s} {len(frame):4d} {s['end_s']:6.0f} {s['static']:8.2f} "
            f"{s['spatiotemporal']:10.2f} {s['gain']:6.0%} {s['timescale_s']:8.0f}",
            flush=True,
        )
    for scenario, scores in by_scenario.items():
        gains = [s["gain"] for s in scores]
        print(
            f"{scenario}: mean RMSE static {statistics.mean(s['static'] for s in scores):.2f} dBm, "
            f"spatio-temporal {statistics.mean(s['spatiotemporal'] for s in scores):.2f} dBm: "
            f"{statistics.mean(gains):.0%} lower on average (least {min(gains):.0%}, most "
            f"{max(gains):.0%}), over {len(scores)} runs ending at "
            f"{statistics.mean(s['end_s'] for s in scores):.0f} s"
        )
    if args.adaptive:
        adaptive = [s for s in specs if s.variant.title != "baseline"]
        print("\n== each map choosing its own samples: RMSE at the end of the run (dBm)")
        for spec in adaptive:
            cells = []
            for backend in ("botorch", "spatiotemporal"):
                chosen = spec.model.backend if backend == "spatiotemporal" else Component(backend)
                model = spec.model.model_copy(update={"backend": chosen})
                started = time.perf_counter()
                frame = execute(spec.model_copy(update={"model": model}))
                seconds = time.perf_counter() - started
                rmse = frame["rmse"].iloc[-1]
                cells.append(f"{backend} {rmse:6.2f} ({len(frame)} samples, {seconds:.0f} s)")
            name = f"{spec.scenario} {spec.variant.title} src {spec.source} t{spec.trial}"
            print(f"{name:36s} " + "; ".join(cells))


if __name__ == "__main__":
    main()
