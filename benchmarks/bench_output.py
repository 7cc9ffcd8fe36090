"""Benchmark: what checked run files cost, against plain Parquet files, in the same run.

A run's files (its table and its maps) are written with its record (SHA-256s,
row count, the outcome) and page checksums, and checked at every resume and
``summarize``. This measures, on the files of a real run of the study (HT,
MaxVar, the study's battery: about 120 rows, a map after every sample) copied
``--files`` times:

- writing: ``write_run`` (maps + record + table, page checksums, hashed)
  against ``write_maps_atomic`` + ``write_atomic`` (the same two files, plain,
  tmp + rename each);
- checking one run: ``inspect_run`` with its record (footers + SHA-256s) and
  without (every page of the table read, checksums verified) against
  ``run_done`` (the two footers only, the check a resume made before) and
  against reading the table (what ``summarize`` does anyway);
- resuming a directory of ``--files`` done runs: the whole check of every file.

Medians over ``--repeats`` passes (each over every file), in milliseconds per
file, with ratios to the reference of the same pass. The machine is shared:
quote the medians and ratios, not one pass.

Run as ``python benchmarks/bench_output.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pyarrow as pa

from adaptsamp.runs import simulate
from adaptsamp.study import expand, parse_study
from adaptsamp.study.storage import (
    inspect_run,
    maps_path,
    read_run,
    record_path,
    run_done,
    run_path,
    write_atomic,
    write_maps_atomic,
    write_run,
)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--files", type=int, default=200, help="run files per pass")
    p.add_argument("--repeats", type=int, default=5, help="timed passes of each operation")
    return p.parse_args(argv)


def run_files() -> tuple[pd.DataFrame, pa.Table]:
    """The table and maps of one real run: HT, MaxVar, the study's battery."""
    cfg = {
        "name": "bench",
        "seed": 1,
        "sweep": {"scenarios": ["HT"], "variants": ["MaxVar"], "sources": [[4, 7]]},
    }
    (spec,) = expand(parse_study(cfg))
    record = simulate(spec)
    record.info = spec.info()
    return record.to_frame(), record.maps_table()


def per_file_ms(action: Callable[[int], object], files: int, repeats: int) -> list[float]:
    """Milliseconds per file of ``action(i)`` over ``files`` files, for each pass."""
    passes = []
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(files):
            action(i)
        passes.append(1e3 * (time.perf_counter() - start) / files)
    return passes


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    frame, maps = run_files()
    print(
        f"python {platform.python_version()}, {os.cpu_count()} cores, load "
        f"{os.getloadavg()[0]:.1f}; table of {len(frame)} rows x {len(frame.columns)} columns, "
        f"{args.files} files a pass, {args.repeats} passes"
    )
    # Each file holds its own run id, as a run's file does.
    frames = [frame.assign(run_id=f"r{i}") for i in range(args.files)]
    with tempfile.TemporaryDirectory() as tmp:
        plain, checked = Path(tmp) / "plain", Path(tmp) / "checked"
        rows: list[tuple[str, list[float], str]] = []
        outcome = {"seconds": 1.0, "worker": "bench:1", "max_rss_mb": 100.0}

        def write_plain(i: int) -> None:
            write_maps_atomic(maps, maps_path(plain, f"r{i}"))
            write_atomic(frames[i], run_path(plain, f"r{i}"))

        ref_write = per_file_ms(write_plain, args.files, args.repeats)
        rows.append(("maps + table, plain Parquet: reference", ref_write, "write"))
        rows.append(
            (
                "write_run (maps + record + table, checksums)",
                per_file_ms(
                    lambda i: write_run(frames[i], checked, f"r{i}", outcome, maps=maps),
                    args.files,
                    args.repeats,
                ),
                "write",
            )
        )
        ref_check = per_file_ms(lambda i: run_done(plain, f"r{i}"), args.files, args.repeats)
        rows.append(("run_done (two footers): reference", ref_check, "check"))
        rows.append(
            (
                "inspect_run with its record (footers + SHA-256s)",
                per_file_ms(lambda i: inspect_run(checked, f"r{i}"), args.files, args.repeats),
                "check",
            )
        )
        rows.append(
            (
                "read_run (the table, as summarize reads it)",
                per_file_ms(lambda i: read_run(run_path(checked, f"r{i}")), args.files, 1),
                "check",
            )
        )
        for i in range(args.files):
            record_path(checked, f"r{i}").unlink()
        rows.append(
            (
                "inspect_run without a record (every page verified)",
                per_file_ms(lambda i: inspect_run(checked, f"r{i}"), args.files, args.repeats),
                "check",
            )
        )
    reference = {"write": statistics.median(ref_write), "check": statistics.median(ref_check)}
    print(f"\n{'operation':<52} {'median ms/file':>14} {'min':>8} {'max':>8} {'ratio':>7}")
    for name, passes, kind in rows:
        median = statistics.median(passes)
        ratio = median / reference[kind]
        print(f"{name:<52} {median:>14.3f} {min(passes):>8.3f} {max(passes):>8.3f} {ratio:>6.2f}x")
    check = statistics.median(rows[3][1])
    print(
        f"\nchecking a study of 700 done runs at resume: ~{700 * check / 1e3:.2f} s "
        f"(with records; {700 * statistics.median(ref_check) / 1e3:.2f} s footers only)"
    )


if __name__ == "__main__":
    main()
