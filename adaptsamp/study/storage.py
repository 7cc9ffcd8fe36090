"""Files of a study directory, each written atomically: run tables and maps, manifest, summaries.

Every write goes to a temporary ``.<name>.<random>.tmp`` file in the target's
directory and is renamed into place once it is complete and flushed, so a
reader, or a study resumed after a crash, sees either no file or a whole one.
A write that fails (a read-only or full disk) leaves nothing behind and raises
an :class:`~adaptsamp.config.errors.OutputError` naming the file.

A run's table ``runs/<run_id>.parquet`` carries its run id and row count in
its Parquet metadata and a checksum on every page; its posterior maps are
``maps/<run_id>.parquet``; beside the table, ``runs/<run_id>.json`` records
both files' SHA-256 with the run's outcome (seconds, worker, memory). They are
written maps, record, table, so a table under its final name has the other
two. :func:`inspect_run` holds a run's files to its record, so a file
truncated, overwritten in part, or copied from another run is found out by
name and never taken for the run's.

Run files are renamed into place without being flushed to the disk first
(``durable=False``): a killed process loses nothing it renamed, and after a
power failure a run whose files did not all reach the disk fails that check
and runs again. Flushing them cost a study of short runs 4 disk flushes, about
16 ms, a run. The manifest and the tables are flushed before they are renamed.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import stat
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from adaptsamp.config.errors import OutputError

RUNS_DIR = "runs"
#: The posterior maps of each run, one file per run beside its table.
MAPS_DIR = "maps"
#: Temporary files of interrupted writes; never taken for results.
TMP_PATTERN = ".*.tmp"
# What write_file_atomic names them: ``.<name>.<random>.tmp``, of a file a study writes.
_OWN_TMP = re.compile(r"^\.[^/]+\.(?:parquet|json|csv|md|html|png|svg)\.[A-Za-z0-9_]+\.tmp$")
#: Keys of a run file's own Parquet metadata.
RUN_ID_KEY, ROWS_KEY = b"adaptsamp.run_id", b"adaptsamp.rows"
# mkstemp creates files readable by their owner only; results should follow the umask.
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def run_path(out: Path, run_id: str) -> Path:
    """Where the table of run ``run_id`` lives under the study directory ``out``."""
    return out / RUNS_DIR / f"{run_id}.parquet"


def maps_path(out: Path, run_id: str) -> Path:
    """Where the posterior maps of run ``run_id`` live under the study directory ``out``."""
    return out / MAPS_DIR / f"{run_id}.parquet"


def record_path(out: Path, run_id: str) -> Path:
    """Where the record of run ``run_id``'s file (checksum, outcome) lives."""
    return out / RUNS_DIR / f"{run_id}.json"


def _why(err: OSError) -> str:
    return err.strerror or errno.errorcode.get(err.errno or 0, "") or str(err)


def write_file_atomic(path: Path, write: Callable[[str], object], durable: bool = True) -> None:
    """Call ``write(tmp)`` to write a temporary file beside ``path``, then rename it into place.

    Args:
        path: Where the file goes.
        write: Writes the whole file at the path it is given.
        durable: Flush the file to the disk before the rename, and the rename after it
            (false for files a checksum holds to, which a power failure may lose).

    Raises:
        OutputError: If it cannot be written (nothing is left behind).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise OutputError(f"{path}: cannot write ({_why(err)})") from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        if durable:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise OutputError(f"{path}: cannot write ({_why(err)})") from None
        raise
    if durable:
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


def write_maps_atomic(table: pa.Table, path: Path, durable: bool = True) -> None:
    """Write a run's maps table (``sample``, ``mean``, ``variance``) atomically.

    Floats are stored byte-stream-split under zstd, which packs smooth maps
    tighter than plain encoding. ``durable``: as in :func:`write_file_atomic`.
    """
    write_file_atomic(
        path,
        lambda tmp: pq.write_table(
            table,
            tmp,
            compression="zstd",
            use_dictionary=False,
            use_byte_stream_split=["mean.list.element", "variance.list.element"],
            write_page_checksum=True,
        ),
        durable,
    )


def write_csv_atomic(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` as CSV (no index), atomically."""
    write_file_atomic(path, lambda tmp: frame.to_csv(tmp, index=False))


def write_text_atomic(text: str, path: Path, durable: bool = True) -> None:
    """Write ``text`` (UTF-8), atomically (``durable``: as in :func:`write_file_atomic`)."""
    write_file_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"), durable)


def write_bytes_atomic(data: bytes, path: Path) -> None:
    """Write ``data`` (a rendered figure, say), atomically."""
    write_file_atomic(path, lambda tmp: Path(tmp).write_bytes(data))


def sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True)
class RunFile:
    """A run file found whole, and what its record says of it.

    Args:
        run_id: The run.
        rows: Rows of its table (samples of the run).
        sha256: Checksum of the file's bytes.
        record: Its record (``runs/<run_id>.json``): the outcome the worker
            reported; empty if the record was lost (the file itself was then
            read through, every page checksum verified).
    """

    run_id: str
    rows: int
    sha256: str
    record: dict[str, Any]


def write_run(
    frame: pd.DataFrame,
    out: Path,
    run_id: str,
    outcome: dict[str, Any],
    maps: pa.Table | None = None,
) -> RunFile:
    """Write a run's maps, its record (checksums, row count, ``outcome``) and its table.

    Each is renamed into place before the next, so a table under its final
    name always has its maps and record (a kill in between leaves files
    without a table, which count for nothing).

    Raises:
        OutputError: If any cannot be written.
    """
    extra: dict[str, Any] = {}
    if maps is not None:
        write_maps_atomic(maps, maps_path(out, run_id), durable=False)
        extra["maps_sha256"] = sha256(maps_path(out, run_id))
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = {
        **(table.schema.metadata or {}),
        RUN_ID_KEY: run_id.encode(),
        ROWS_KEY: b"%d" % len(frame),
    }
    table = table.replace_schema_metadata(meta)
    path = run_path(out, run_id)
    record: dict[str, Any] = {"run_id": run_id, "rows": len(frame)}

    def write(tmp: str) -> None:
        pq.write_table(table, tmp, write_page_checksum=True)
        record.update(sha256=sha256(Path(tmp)), bytes=os.path.getsize(tmp), **extra, **outcome)
        text = json.dumps(record, sort_keys=True) + "\n"
        write_text_atomic(text, record_path(out, run_id), durable=False)

    write_file_atomic(path, write, durable=False)
    return RunFile(run_id, len(frame), record["sha256"], record)


class BadRunFile(Exception):
    """A run file that is not its run's whole table; ``str(err)`` says why."""


def inspect_run(out: Path, run_id: str, expected_sha256: str | None = None) -> RunFile | None:
    """The run file of ``run_id`` if it is whole and its own, None if there is none.

    With its record, the file's checksum and row count must be the record's
    (and the record's run id its name's); without one, every page is read
    and its checksum verified. Either way the file's own metadata must name
    this run. ``expected_sha256`` (the manifest's) must match too, if given.

    Raises:
        BadRunFile: Saying what is wrong with it.
    """
    path = run_path(out, run_id)
    if not path.is_file():
        return None
    try:
        meta = pq.read_metadata(path)
    except (OSError, ValueError, pa.ArrowException):
        raise BadRunFile("not a whole Parquet file (truncated?)") from None
    own = meta.metadata or {}
    if own.get(RUN_ID_KEY, run_id.encode()) != run_id.encode():
        other = own[RUN_ID_KEY].decode(errors="replace")
        raise BadRunFile(f"holds the table of another run ({other})")
    record = _read_record(out, run_id)
    digest = sha256(path)
    if record:
        if record.get("run_id") != run_id or record.get("rows") != meta.num_rows:
            raise BadRunFile("does not match its record (another run's file, or its record?)")
        if record.get("sha256") != digest:
            raise BadRunFile("its checksum differs from its record's (overwritten in part?)")
    else:
        _read_through(path, run_id, meta.num_rows)
    if expected_sha256 is not None and expected_sha256 != digest:
        raise BadRunFile("its checksum differs from the manifest's (replaced?)")
    _check_maps(out, run_id, record)
    return RunFile(run_id, meta.num_rows, digest, record)


def _check_maps(out: Path, run_id: str, record: dict[str, Any]) -> None:
    """The run's maps must be whole, and the record's if it names them."""
    path = maps_path(out, run_id)
    if not is_complete(path):
        raise BadRunFile(f"its maps file {MAPS_DIR}/{path.name} is missing or not whole")
    if "maps_sha256" in record and record["maps_sha256"] != sha256(path):
        raise BadRunFile(f"its maps file {MAPS_DIR}/{path.name} differs from its record's")


def read_records(out: Path) -> list[dict[str, Any]]:
    """The records of every run file in study directory ``out`` (those that read)."""
    found = (_read_record(out, p.stem) for p in sorted((out / RUNS_DIR).glob("*.parquet")))
    return [r for r in found if r]


def _read_record(out: Path, run_id: str) -> dict[str, Any]:
    try:
        record = json.loads(record_path(out, run_id).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return record if isinstance(record, dict) else {}


def _read_through(path: Path, run_id: str, rows: int) -> None:
    """Read every page of a run file, checksums verified; its run ids must be its own."""
    try:
        table = pq.read_table(path, page_checksum_verification=True)
    except (OSError, ValueError, pa.ArrowException) as err:
        raise BadRunFile(f"unreadable ({' '.join(str(err).split())[:80]})") from None
    if table.num_rows != rows:
        raise BadRunFile("its row count differs from its footer's")
    if rows and "run_id" in table.column_names:
        ids = set(table.column("run_id").to_pylist())
        if ids != {run_id}:
            raise BadRunFile(f"holds the table of another run ({sorted(map(str, ids))[0]})")


def remove_run(out: Path, run_id: str) -> None:
    """Delete a run's files and its record (a bad file, to be run again)."""
    for path in (run_path(out, run_id), record_path(out, run_id), maps_path(out, run_id)):
        path.unlink(missing_ok=True)


def clean_stale(directory: Path) -> int:
    """Delete temporary files left by interrupted writes in ``directory``; how many.

    Only what :func:`write_file_atomic` names its files (``.<name>.<random>.tmp`` of a
    file a study writes), regular files of this user's: anything else of that pattern
    is someone else's, and kept.
    """
    count = 0
    uid = os.getuid() if hasattr(os, "getuid") else None
    for tmp in directory.glob(TMP_PATTERN):
        if not _OWN_TMP.match(tmp.name):
            continue
        try:
            info = tmp.lstat()
        except OSError:
            continue
        if not stat.S_ISREG(info.st_mode) or (uid is not None and info.st_uid != uid):
            continue
        tmp.unlink(missing_ok=True)
        count += 1
    return count


def is_complete(path: Path) -> bool:
    """Whether ``path`` holds a whole Parquet file (its footer reads)."""
    if not path.is_file():
        return False
    try:
        pq.read_metadata(path)
    except (OSError, ValueError, pa.ArrowException):
        return False
    return True


def run_done(out: Path, run_id: str) -> bool:
    """Whether run ``run_id`` of study ``out`` has both files whole (their footers read);
    :func:`inspect_run` checks them against their record too."""
    return is_complete(run_path(out, run_id)) and is_complete(maps_path(out, run_id))


def read_run(path: Path) -> pd.DataFrame:
    """The table of one run file."""
    return pd.read_parquet(path)


def read_maps(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The maps of one run: samples `m`, means `m x c` and variances `m x c` (float32)."""
    table = pq.read_table(path)
    samples = table.column("sample").to_numpy()

    def matrix(name: str) -> np.ndarray:
        flat = table.column(name).combine_chunks().flatten().to_numpy()
        return flat.reshape(len(samples), -1) if len(samples) else flat.reshape(0, 0)

    return samples, matrix("mean"), matrix("variance")
