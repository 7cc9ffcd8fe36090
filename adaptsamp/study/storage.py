"""Run files on disk: one Parquet file per run, written atomically."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pandas as pd

RUNS_DIR = "runs"


def run_path(out: Path, run_id: str) -> Path:
    """Where the table of run ``run_id`` lives under the study directory ``out``."""
    return out / RUNS_DIR / f"{run_id}.parquet"


def write_atomic(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` as Parquet under a temporary name, then rename it into place.

    A reader (or a resumed study) therefore sees either no file or a complete one.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        frame.to_parquet(tmp, index=False)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_run(path: Path) -> pd.DataFrame:
    """The table of one run file."""
    return pd.read_parquet(path)
