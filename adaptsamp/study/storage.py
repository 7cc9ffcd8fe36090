"""Files of a study directory, each written atomically: run tables and maps, manifest, summaries.

Every write goes to a temporary ``.<name>.<random>.tmp`` file in the target's
directory and is renamed into place once it is complete and flushed, so a
reader, or a study resumed after a crash, sees either no file or a whole one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

RUNS_DIR = "runs"
#: The posterior maps of each run, one file per run beside its table.
MAPS_DIR = "maps"
#: Temporary files of interrupted writes; never taken for results.
TMP_PATTERN = ".*.tmp"
# mkstemp creates files readable by their owner only; results should follow the umask.
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def run_path(out: Path, run_id: str) -> Path:
    """Where the table of run ``run_id`` lives under the study directory ``out``."""
    return out / RUNS_DIR / f"{run_id}.parquet"


def maps_path(out: Path, run_id: str) -> Path:
    """Where the posterior maps of run ``run_id`` live under the study directory ``out``."""
    return out / MAPS_DIR / f"{run_id}.parquet"


def write_file_atomic(path: Path, write: Callable[[str], object]) -> None:
    """Call ``write(tmp)`` to write a temporary file beside ``path``, then rename it into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def _fsync_dir(directory: Path) -> None:
    # Makes the rename itself durable on POSIX; directories cannot be opened on Windows.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` as Parquet under a temporary name, then rename it into place."""
    write_file_atomic(path, lambda tmp: frame.to_parquet(tmp, index=False))


def write_maps_atomic(table: pa.Table, path: Path) -> None:
    """Write a run's maps table (``sample``, ``mean``, ``variance``) atomically.

    Floats are stored byte-stream-split under zstd, which packs smooth maps
    tighter than plain encoding.
    """
    write_file_atomic(
        path,
        lambda tmp: pq.write_table(
            table,
            tmp,
            compression="zstd",
            use_dictionary=False,
            use_byte_stream_split=["mean.list.element", "variance.list.element"],
        ),
    )


def write_csv_atomic(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` as CSV (no index), atomically."""
    write_file_atomic(path, lambda tmp: frame.to_csv(tmp, index=False))


def write_text_atomic(text: str, path: Path) -> None:
    """Write ``text`` (UTF-8), atomically."""
    write_file_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_bytes_atomic(data: bytes, path: Path) -> None:
    """Write ``data`` (a rendered figure, say), atomically."""
    write_file_atomic(path, lambda tmp: Path(tmp).write_bytes(data))


def is_complete(path: Path) -> bool:
    """Whether ``path`` holds a whole run file.

    Writes are tmp + rename, so existing under the final name means complete;
    the Parquet footer is read too, as a guard against files copied or synced
    by other tools (a truncated copy has no footer).
    """
    if not path.is_file():
        return False
    try:
        pq.read_metadata(path)
    except (OSError, ValueError):
        return False
    return True


def run_done(out: Path, run_id: str) -> bool:
    """Whether run ``run_id`` of study ``out`` is complete: its table and its maps."""
    return is_complete(run_path(out, run_id)) and is_complete(maps_path(out, run_id))


def clean_stale(directory: Path) -> int:
    """Delete temporary files left by interrupted writes in ``directory``; how many."""
    count = 0
    for tmp in directory.glob(TMP_PATTERN):
        tmp.unlink(missing_ok=True)
        count += 1
    return count


def read_run(path: Path) -> pd.DataFrame:
    """The table of one run file."""
    return pd.read_parquet(path)


def read_maps(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The maps of one run: samples `m`, means `m x c` and variances `m x c` (float32)."""
    table = pq.read_table(path)
    samples = table.column("sample").to_numpy()

    def matrix(name: str) -> np.ndarray:
        flat = table.column(name).combine_chunks().flatten().to_numpy()
        return flat.reshape(len(samples), -1)

    return samples, matrix("mean"), matrix("variance")
