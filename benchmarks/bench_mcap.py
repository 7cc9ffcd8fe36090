"""Benchmark: a run's MCAP log against its Parquet files, in bytes and in time.

The same run is executed the way a study's worker executes it
(:func:`adaptsamp.study.worker.run_one`: simulate, then write the maps, the record
and the table), with and without ``record: {mcap: true}``, alternately,
``--repeats`` times each; the figures are the MCAP log's size over the run's
Parquet files (its table and its maps), and the median wall time of a run with
the log over one without.

Two sites (``--site``):

- ``study`` (default): the reference study's 9 x 14 m area at 1 m (150
  candidates), one UAV on a random walk then MaxVar, the map kept after every
  sample (the study's default), ``--samples`` measurements (3,000).
- ``large``: ``configs/large.yaml``'s 100 x 100 m site (10,201 candidates, five
  UGVs, about 3,000 MaxVar samples, the sparse map beyond 500 points), the map
  kept every 100 samples.

Targets: the log within 2x the Parquet files' size, and the run with it at most
1.1x the run without. Run as ``python benchmarks/bench_mcap.py`` (``--help``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import yaml

from adaptsamp.config.schema import RecordConfig
from adaptsamp.runs import RunSpec
from adaptsamp.study import expand, parse_study
from adaptsamp.study.worker import run_one

ROOT = Path(__file__).resolve().parents[1]


def study_site(samples: int) -> dict:
    """One UAV on the study's area, its battery enough for about ``samples`` measurements
    (each takes 2.15 s, and MaxVar's legs on a 1 m grid about 1.9 s more)."""
    return {
        "name": "bench-mcap",
        "seed": 5,
        "field": {"name": "wifi", "path_loss_exponent": 3, "log_base": "e"},
        "scenarios": {"RW": {"team": {"battery_s": 4.07 * samples}}},
        "run": {"max_samples": 2 * samples},
        "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"], "sources": [[4, 7]]},
    }


def large_site() -> dict:
    """``configs/large.yaml``, its MaxVar run alone."""
    cfg = yaml.safe_load((ROOT / "configs" / "large.yaml").read_text())
    cfg["sweep"]["variants"] = ["MaxVar"]
    return cfg


def timed(spec: RunSpec, out: Path) -> float:
    start = time.perf_counter()
    outcome = run_one(spec, str(out))
    seconds = time.perf_counter() - start
    if outcome.status != "done":
        raise SystemExit(f"the run failed: {outcome.error}")
    return seconds


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--site", choices=("study", "large"), default="study", help="(study)")
    p.add_argument("--samples", type=int, default=3000, help="samples of the study site (3000)")
    p.add_argument("--repeats", type=int, default=3, help="runs of each kind (3)")
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args()

    cfg = study_site(args.samples) if args.site == "study" else large_site()
    (plain,) = expand(parse_study(cfg))
    logged = plain.model_copy(
        update={"record": RecordConfig(maps_every=plain.record.maps_every, mcap=True)}
    )
    import adaptsamp.mcap_log  # noqa: F401  (a worker imports it once, not once a run)

    root = Path(tempfile.mkdtemp(prefix="bench-mcap-"))
    try:
        without, with_log = [], []
        for k in range(args.repeats):  # alternately, so a change of the machine's load hits both
            without.append(timed(plain, root / f"plain{k}"))
            with_log.append(timed(logged, root / f"mcap{k}"))
        out = root / "mcap0"
        run_id = logged.run_id
        log = out / "logs" / f"{run_id}.mcap"
        table, maps = out / "runs" / f"{run_id}.parquet", out / "maps" / f"{run_id}.parquet"
        parquet = table.stat().st_size + maps.stat().st_size
        rows = len(__import__("pandas").read_parquet(table))
        figures = {
            "site": args.site,
            "samples": rows,
            "candidates": len(plain.workspace.grid().candidates()),
            "maps_every": plain.record.maps_every,
            "mcap_bytes": log.stat().st_size,
            "parquet_bytes": parquet,
            "table_bytes": table.stat().st_size,
            "maps_bytes": maps.stat().st_size,
            "size_ratio": log.stat().st_size / parquet,
            "run_s_median": statistics.median(without),
            "run_with_mcap_s_median": statistics.median(with_log),
            "time_ratio": statistics.median(with_log) / statistics.median(without),
            "repeats": args.repeats,
        }
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(
        f"{figures['site']} site: {rows:,} samples, {figures['candidates']:,} candidates, "
        f"maps every {figures['maps_every']}"
    )
    print(
        f"MCAP log {figures['mcap_bytes'] / 1e6:.2f} MB; Parquet files "
        f"{parquet / 1e6:.2f} MB (table {figures['table_bytes'] / 1e6:.2f}, maps "
        f"{figures['maps_bytes'] / 1e6:.2f}): size ratio {figures['size_ratio']:.2f} (target <= 2)"
    )
    print(
        f"run + files: median {figures['run_s_median']:.2f} s without the log, "
        f"{figures['run_with_mcap_s_median']:.2f} s with it: time ratio "
        f"{figures['time_ratio']:.3f} (target <= 1.10; {args.repeats} of each, alternately)"
    )
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")


if __name__ == "__main__":
    main()
