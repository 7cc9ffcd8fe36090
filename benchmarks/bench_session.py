"""Benchmark: a Session's ``ask`` after ``tell`` at N samples, against the engine's own
per-sample time in the same process.

A robot of the RW scenario (its battery large enough for ``--samples``) is told
the Wi-Fi field's noisy values at the waypoints it asks for, up to ``--samples``
measurements; the next ``--repeats`` tell + ask pairs are then timed one by one
(a tell maps the value and re-learns the hyperparameters; the ask scores the
candidates). The reference is the engine running the same run (same seed, the
field, the records) through ``adaptsamp.study.execute``: its wall time over its
samples. The tell + ask median must stay well under 20 ms at 200 samples.

Also timed: saving the state file, and loading it, from its snapshot and by
replaying every call (the snapshot removed).

Run as ``python benchmarks/bench_session.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch

from adaptsamp import Session
from adaptsamp.fields import FIELDS
from adaptsamp.session.resume import snapshot_path
from adaptsamp.study import execute, expand, parse_study


def config(samples: int, variant: str) -> dict:
    battery = 2.15 * (samples + 50)  # the UAV's time per sample, with room for travel
    return {
        "name": "bench-session",
        "seed": 5,
        "scenarios": {"RW": {"team": {"battery_s": battery}}},
        "run": {"max_samples": samples + 100},
        "sweep": {"scenarios": ["RW"], "variants": [variant], "sources": [[4, 7]]},
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=200, help="measurements before timing (200)")
    p.add_argument("--repeats", type=int, default=30, help="timed tell + ask pairs (30)")
    p.add_argument("--variant", default="MaxVar", help="the variant (MaxVar)")
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args()

    cfg = config(args.samples + args.repeats, args.variant)
    (spec,) = expand(parse_study(cfg))
    start = time.perf_counter()
    frame = execute(spec)
    engine_ms = (time.perf_counter() - start) * 1e3 / len(frame)

    field = FIELDS.build(spec.field, bounds=spec.workspace.grid().bounds)
    noise = torch.Generator().manual_seed(11)
    session = Session.from_config(cfg, seed=spec.seed)

    def measure() -> tuple[float, float, float]:
        target = session.robots[0].heading_to
        assert target is not None
        return float(target[0]), float(target[1]), float(field(target, generator=noise))

    session.ask(0)
    for _ in range(args.samples):
        session.tell(0, *measure())
        session.ask(0)
    pairs, asks = [], []
    for _ in range(args.repeats):
        x, y, value = measure()
        t0 = time.perf_counter()
        session.tell(0, x, y, value)
        t1 = time.perf_counter()
        session.ask(0)
        t2 = time.perf_counter()
        pairs.append((t2 - t0) * 1e3)
        asks.append((t2 - t1) * 1e3)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.session"
        t0 = time.perf_counter()
        session.save(path)
        save_ms = (time.perf_counter() - t0) * 1e3
        t0 = time.perf_counter()
        resumed = Session.load(path).resumed
        load_ms = (time.perf_counter() - t0) * 1e3
        snapshot_path(path).unlink(missing_ok=True)
        t0 = time.perf_counter()
        Session.load(path)
        replay_ms = (time.perf_counter() - t0) * 1e3

    figures = {
        "samples": args.samples,
        "variant": args.variant,
        "tell_ask_ms_median": statistics.median(pairs),
        "tell_ask_ms_max": max(pairs),
        "ask_ms_median": statistics.median(asks),
        "engine_ms_per_sample": engine_ms,
        "ratio_to_engine": statistics.median(pairs) / engine_ms,
        "save_ms": save_ms,
        "load_ms": load_ms,
        "load_snapshot": resumed,
        "load_replay_ms": replay_ms,
    }
    print(f"== Session at {args.samples} samples ({args.variant}, {args.repeats} timed pairs)")
    print(
        f"tell + ask: median {figures['tell_ask_ms_median']:.2f} ms "
        f"(max {figures['tell_ask_ms_max']:.2f}); ask alone {figures['ask_ms_median']:.2f} ms"
    )
    print(
        f"engine, the same run: {engine_ms:.2f} ms per sample; tell + ask / engine = "
        f"{figures['ratio_to_engine']:.2f}x"
    )
    print(
        f"state file: save {save_ms:.1f} ms, load {load_ms:.0f} ms "
        f"({'from its snapshot' if resumed else 'no snapshot: replayed'}), "
        f"replaying its {len(session.events)} calls {replay_ms:.0f} ms"
    )
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
