"""Benchmark: what keeping the posterior maps costs a run, and how long a study's report takes.

Two figures, each against a reference measured in the same process:

- maps: the same runs simulated keeping the map after every sample
  (``record.maps_every = 1``, the default) and, as the reference, by the
  engine with its map keeping switched off, in turn; plus encoding each
  run's maps file against encoding its run file; medians over the runs and
  the median of the per-run ratios.
- report: ``write_report`` of a study directory, against reading its run files
  (``load_results``), with the time of each figure; medians over repeats.

Run as ``python benchmarks/bench_report.py --study DIR`` for the report of an
existing study (e.g. the 700-run one), and ``--config configs/quick.yaml`` for
the maps (``--help`` for options). Nothing here asserts a time: it prints.
"""

from __future__ import annotations

import argparse
import io
import statistics
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pyarrow.parquet as pq

from adaptsamp.engine import Simulation
from adaptsamp.report import write_report
from adaptsamp.runs import simulate
from adaptsamp.study import expand, load_results, load_study


def _median_ms(values: list[float]) -> float:
    return 1000 * statistics.median(values)


@contextmanager
def maps_not_kept() -> Iterator[None]:
    """The engine as it was before it kept maps: no snapshot is taken at all."""
    keep = Simulation._keep_map
    Simulation._keep_map = lambda self, mean, variance: None
    try:
        yield
    finally:
        Simulation._keep_map = keep


def bench_maps(config: Path, runs: int) -> None:
    """Simulate each run keeping every map and keeping none (the reference), alternating
    which goes first, after a warm-up run; encode its maps file and its run file."""
    specs = expand(load_study(config))[:runs]
    kept, none, write_maps, write_rows = [], [], [], []
    simulate(specs[0])  # warm-up: imports, caches
    for k, spec in enumerate(specs):
        for keep in (True, False) if k % 2 == 0 else (False, True):
            start = time.perf_counter()
            if keep:
                record = simulate(spec)
                kept.append(time.perf_counter() - start)
            else:
                with maps_not_kept():
                    simulate(spec)
                none.append(time.perf_counter() - start)
        start = time.perf_counter()
        pq.write_table(
            record.maps_table(),
            io.BytesIO(),
            compression="zstd",
            use_dictionary=False,
            use_byte_stream_split=["mean.list.element", "variance.list.element"],
        )
        write_maps.append(time.perf_counter() - start)
        start = time.perf_counter()
        record.to_frame().to_parquet(io.BytesIO(), index=False)
        write_rows.append(time.perf_counter() - start)
    ratio = statistics.median(a / b for a, b in zip(kept, none, strict=True))
    total = statistics.median(
        (a + m + r) / (b + r) for a, b, m, r in zip(kept, none, write_maps, write_rows, strict=True)
    )
    print(f"== maps: {len(specs)} runs of {config}, each simulated both ways in turn")
    print(f"median ms per run, every map kept:        {_median_ms(kept):9.1f}")
    print(f"median ms per run, no map (reference):    {_median_ms(none):9.1f}")
    print(f"ratio kept / none (median of pairs):      {ratio:9.3f}")
    print(f"median ms to encode the maps file:        {_median_ms(write_maps):9.2f}")
    print(f"median ms to encode the run file:         {_median_ms(write_rows):9.2f}")
    print(f"ratio with both files encoded (median):   {total:9.3f}")


def bench_report(study: Path, repeats: int) -> None:
    """Write the report of ``study`` ``repeats`` times; read its run files as often."""
    reads, reports, steps = [], [], {}
    for _ in range(repeats):
        start = time.perf_counter()
        results = load_results(study)
        reads.append(time.perf_counter() - start)
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            written = write_report([study], out=Path(tmp) / "report", progress=False)
            reports.append(time.perf_counter() - start)
        for step, seconds in written.seconds.items():
            steps.setdefault(step, []).append(seconds)
    runs, samples = results.steps["run_id"].nunique(), len(results.steps)
    read, report = statistics.median(reads), statistics.median(reports)
    print(f"== report: {study} ({runs} runs, {samples} samples), {repeats} repeats")
    print(f"median s to read the run files (reference): {read:7.2f}")
    print(f"median s to write the report:               {report:7.2f}")
    print(f"ratio report / read: {report / read:.1f}")
    print("median s of each step (figures drawn and rendered):")
    for step, seconds in steps.items():
        print(f"  {step:24s} {statistics.median(seconds):6.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, help="a study config whose runs time the maps")
    parser.add_argument("--runs", type=int, default=8, help="runs of --config to simulate")
    parser.add_argument("--study", type=Path, help="a study directory to report")
    parser.add_argument("--repeats", type=int, default=3, help="reports written")
    args = parser.parse_args()
    if args.config is None and args.study is None:
        parser.error("give --config, --study or both")
    if args.config is not None:
        bench_maps(args.config, args.runs)
    if args.study is not None:
        bench_report(args.study, args.repeats)


if __name__ == "__main__":
    main()
