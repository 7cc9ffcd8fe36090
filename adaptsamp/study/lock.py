"""One study at a time in a study directory: the lock file ``DIR/.lock``.

A study that runs holds an exclusive lock on ``DIR/.lock`` (``flock``) and
writes its process id, host and start time into it; a second study started
on the same directory reads them and refuses to start. The operating system
releases the lock when its holder dies, however it died, so a lock left by a
killed study is stale by construction: the next study takes it over and says
whose it was. On a filesystem without ``flock`` the file itself is the lock
(created exclusively, removed on release), and one left by a process no
longer running on this host is taken over.

The lock file is opened without following a symbolic link and must be a
regular file: a link or a special file planted at ``DIR/.lock`` is refused,
never written through (its target is left as it was).
"""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
import warnings
from datetime import datetime, timezone
from pathlib import Path
from types import TracebackType
from typing import Any

from adaptsamp.config.errors import OutputError, StudyWarning

try:
    import fcntl
except ImportError:  # Windows
    fcntl = None  # type: ignore[assignment]

LOCK = ".lock"
# Never through a link; never blocking on a FIFO planted in the lock's place.
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)


def _why(err: OSError) -> str:
    return err.strerror or str(err)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


class StudyLock:
    """Holds study directory ``out`` for one study (creating the directory if needed).

    Args:
        out: The study directory.

    Raises (on entering):
        OutputError: If the directory cannot be created or written, or another
            study holds it (naming its pid and host).
    """

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out / LOCK
        self._fd: int | None = None
        self._exclusive_file = fcntl is None

    def __enter__(self) -> StudyLock:
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputError(f"--out {self.out}: cannot create it ({_why(err)})") from None
        if not self._exclusive_file:
            try:
                self._take_flock()
                return self
            except _NoFlock:
                self._exclusive_file = True
        self._take_file()
        return self

    def _holder(self) -> dict[str, Any]:
        try:
            fd = os.open(self.path, os.O_RDONLY | _NOFOLLOW)
            try:
                text = os.read(fd, 4096) if stat.S_ISREG(os.fstat(fd).st_mode) else b""
            finally:
                os.close(fd)
            holder = json.loads(text.decode("utf-8") or "{}")
        except (OSError, ValueError):
            return {}
        return holder if isinstance(holder, dict) else {}

    def _refuse(self, holder: dict[str, Any]) -> OutputError:
        who = f"pid {holder.get('pid', '?')} on {holder.get('host', '?')}"
        since = f", since {holder['started']}" if "started" in holder else ""
        return OutputError(
            f"--out {self.out}: another study is running there ({who}{since}); "
            "wait for it to end, or use another --out"
        )

    def _me(self) -> str:
        return json.dumps(
            {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            }
        )

    def _not_a_file(self) -> OutputError:
        return OutputError(
            f"--out {self.out}: {self.path} is a symbolic link or not a regular file; a study "
            "writes its lock there itself (remove it, or use another --out)"
        )

    def _open(self, flags: int) -> int:
        """The lock file opened with ``flags``, refused if it is a link or a special file."""
        try:
            fd = os.open(self.path, flags | _NOFOLLOW, 0o666)
        except OSError as err:
            if err.errno == errno.ELOOP or self.path.is_symlink():
                raise self._not_a_file() from None
            raise
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise self._not_a_file()
        return fd

    def _take_flock(self) -> None:
        try:
            fd = self._open(os.O_RDWR | os.O_CREAT)
        except OSError as err:
            raise OutputError(f"--out {self.out}: cannot write there ({_why(err)})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise self._refuse(self._holder()) from None
        except OSError as err:  # no flock here (e.g. some network filesystems)
            os.close(fd)
            raise _NoFlock from err
        self._warn_if_stale(self._holder())
        self._fd = fd
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, self._me().encode(), 0)
        except OSError as err:
            self.__exit__(None, None, None)
            raise OutputError(f"--out {self.out}: cannot write there ({_why(err)})") from None

    def _take_file(self) -> None:
        for _ in range(2):
            try:
                fd = self._open(os.O_WRONLY | os.O_CREAT | os.O_EXCL)
            except FileExistsError:
                if self.path.is_symlink() or not self.path.is_file():
                    raise self._not_a_file() from None
                holder = self._holder()
                pid, host = holder.get("pid"), holder.get("host")
                if host == socket.gethostname() and isinstance(pid, int) and not _alive(pid):
                    self._warn_if_stale(holder)
                    self.path.unlink(missing_ok=True)
                    continue
                raise self._refuse(holder) from None
            except OSError as err:
                raise OutputError(f"--out {self.out}: cannot write there ({_why(err)})") from None
            self._fd = fd
            try:
                os.write(fd, self._me().encode())
            except OSError as err:
                self.__exit__(None, None, None)
                raise OutputError(f"--out {self.out}: cannot write there ({_why(err)})") from None
            return
        raise self._refuse(self._holder())

    def _warn_if_stale(self, holder: dict[str, Any]) -> None:
        if holder.get("pid") is not None:
            warnings.warn(
                f"--out {self.out}: taking over the lock of a study that is no longer "
                f"running (pid {holder.get('pid')} on {holder.get('host')})",
                StudyWarning,
                stacklevel=4,
            )

    def __exit__(
        self,
        kind: type[BaseException] | None,
        err: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._fd is None:
            return
        try:
            if self._exclusive_file:
                self.path.unlink(missing_ok=True)
            else:
                # The file stays: deleting a locked file would let a third study lock
                # a new one while a second still waits on this one.
                os.ftruncate(self._fd, 0)
        except OSError:
            pass
        finally:
            os.close(self._fd)  # releases the flock
            self._fd = None


class _NoFlock(Exception):
    """The filesystem does not support ``flock``."""
