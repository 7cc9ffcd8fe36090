"""Readers of recorded measurements: a registry by format, chosen from the file's name."""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

from pydantic import ValidationError

from adaptsamp.recorded.recording import (
    OptionError,
    Recording,
    RecordingError,
    UnknownOptionError,
    option_error,
)
from adaptsamp.registry import Registry


class RecordReader(ABC):
    """Reads one kind of file into a :class:`Recording`.

    A reader declares its options as keyword parameters of ``__init__`` with
    the types of :mod:`adaptsamp.options` (the registry validates them), and
    the file names it reads.
    """

    #: Name endings (lower case, with the dot) of the files this reader reads.
    suffixes: ClassVar[tuple[str, ...]] = ()
    #: Whether it reads a directory (a ROS 2 bag is one) rather than a file.
    reads_directories: ClassVar[bool] = False

    @abstractmethod
    def read(self, path: Path) -> Recording:
        """The recording in ``path``.

        Raises:
            RecordingError: If the file is empty, foreign, corrupt or lacks
                what the reader needs; the message says where.
        """


#: Readers by format name; ``adaptsamp.recorded`` registers csv, parquet, ros1, ros2.
READERS: Registry[RecordReader] = Registry("reader", base=RecordReader)


def reader_for(path: Path) -> str:
    """The name of the reader of ``path``, from its name (or a directory's kind).

    Raises:
        RecordingError: If it does not exist or no reader reads such files.
    """
    if not path.exists():
        raise RecordingError(f"{path}: no such file or directory")
    names = READERS.names()
    if path.is_dir():
        for name in names:
            if READERS.entry(name).factory.reads_directories:  # type: ignore[attr-defined]
                return name
        raise RecordingError(f"{path}: a directory, and no reader reads directories")
    suffix = path.suffix.lower()
    known: list[str] = []
    for name in names:
        suffixes = READERS.entry(name).factory.suffixes  # type: ignore[attr-defined]
        if suffix in suffixes:
            return name
        known.extend(suffixes)
    raise RecordingError(
        f"{path}: cannot tell the format from the name; known endings: {', '.join(known)}"
    )


def read_recording(path: Path | str, **options: Any) -> Recording:
    """Read ``path`` with the reader its name calls for.

    Args:
        path: A CSV or Parquet file, a ROS 1 ``.bag``, or a ROS 2 bag
            (its directory, or its ``.db3`` / ``.mcap`` file).
        options: The reader's options (for bags: ``pose_topic``,
            ``value_topic``, ``max_dt``, ``stamps``); None values are left out,
            so the reader's own defaults apply.

    Raises:
        RecordingError: If the file cannot be used (:class:`OptionError` for a
            bad option); nothing is half-read.
    """
    path = Path(path)
    name = reader_for(path)
    given = {k: v for k, v in options.items() if v is not None}
    try:
        reader = READERS.build({"name": name, **given})
    except ValidationError as err:
        error = option_error(err)
        if isinstance(error, UnknownOptionError):
            raise OptionError(error.option, f"not an option of {name} files") from None
        raise error from None
    return reader.read(path)
