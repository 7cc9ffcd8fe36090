"""Resuming a session without replaying its calls: a sealed snapshot beside its state file.

The state file (:mod:`adaptsamp.session.session`) is the truth: the config and
every call, replayed to rebuild the session bit for bit. Replaying costs a
re-fit per measurement, so a call at the 5,000th sample would redo 5,000 fits;
instead, each save also writes ``STATE.resume``, the session's objects after
its last call (the map's data, factor and hyperparameters with its optimiser's
warm start, the variant's, openings', robots' and random streams' state), and a
load that finds a snapshot it can trust takes them as they are: the same
objects the replay would rebuild, so the same bits from there on.

A snapshot is a pickle, which can run code when it is read, so it is read only
when sealed by this user: an HMAC-SHA256 under a key of the user's own
(``$XDG_STATE_HOME/adaptsamp/resume.key``, created on first use, readable by
its owner only), over the snapshot and the SHA-256 of the state file it was
written with, and the versions of Python, PyTorch and adaptsamp. A snapshot
from another user or machine, of another state, of other versions, cut short
or changed, is ignored and the calls are replayed: a snapshot can make a load
faster, never different.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import os
import pickle
import platform
import secrets
import stat
from pathlib import Path
from typing import Any

import torch

from adaptsamp.study.storage import write_bytes_atomic

#: What a snapshot file starts with.
MAGIC = b"adaptsamp-resume 1\n"
#: The largest snapshot read (a session at 100,000 samples is a few tens of MiB).
MAX_BYTES = 1 << 30
_KEY_BYTES = 32
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)


def snapshot_path(state: Path) -> Path:
    """Where the snapshot of state file ``state`` lives."""
    return state.with_name(state.name + ".resume")


def _key_path() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(Path.home(), ".local", "state")
    return Path(base) / "adaptsamp" / "resume.key"


def _read_private(path: Path) -> bytes | None:
    """The bytes of ``path`` if it is a regular file of this user's that only they can read."""
    try:
        fd = os.open(path, os.O_RDONLY | _NOFOLLOW)
    except OSError:
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_mode & 0o077:
            return None
        if hasattr(os, "getuid") and info.st_uid != os.getuid():
            return None
        return os.read(fd, _KEY_BYTES + 1)
    finally:
        os.close(fd)


def key() -> bytes | None:
    """This user's sealing key (created on first use), or None where it cannot be kept."""
    path = _key_path()
    found = _read_private(path)
    if found is not None:
        return found if len(found) == _KEY_BYTES else None
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o600)
    except FileExistsError:  # another process made it first
        found = _read_private(path)
        return found if found is not None and len(found) == _KEY_BYTES else None
    except OSError:
        return None
    try:
        os.write(fd, secrets.token_bytes(_KEY_BYTES))
    finally:
        os.close(fd)
    found = _read_private(path)
    return found if found is not None and len(found) == _KEY_BYTES else None


def _stamp(written_by: str) -> bytes:
    """The versions a pickle depends on."""
    return repr((platform.python_version(), torch.__version__, written_by)).encode()


def _seal(secret: bytes, state_sha256: str, written_by: str, body: bytes) -> bytes:
    mac = hmac.new(secret, MAGIC, hashlib.sha256)
    for part in (state_sha256.encode(), _stamp(written_by), body):
        mac.update(len(part).to_bytes(8, "big"))
        mac.update(part)
    return mac.digest()


def write(state: Path, state_sha256: str, written_by: str, objects: dict[str, Any]) -> None:
    """Write the snapshot of ``objects``, sealed to the state whose checksum is given and
    to the versions of adaptsamp and its algorithm, ``written_by``.

    Best effort: without a key, or if it cannot be written, there is no snapshot
    (and the next load replays); a stale one is removed.
    """
    path = snapshot_path(state)
    secret = key()
    try:
        if secret is None:
            raise OSError("no key")
        body = pickle.dumps(objects, protocol=pickle.HIGHEST_PROTOCOL)
        write_bytes_atomic(MAGIC + _seal(secret, state_sha256, written_by, body) + body, path)
    except Exception:  # noqa: BLE001 - a snapshot only ever saves time
        with contextlib.suppress(OSError):
            path.unlink(missing_ok=True)


def read(state: Path, state_sha256: str, written_by: str) -> dict[str, Any] | None:
    """The objects of the snapshot of ``state``, if there is one sealed to it (and to
    ``written_by``) by this user."""
    secret = key()
    if secret is None:
        return None
    try:
        fd = os.open(snapshot_path(state), os.O_RDONLY | _NOFOLLOW)
    except OSError:
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_BYTES:
            return None
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    finally:
        os.close(fd)
    head = len(MAGIC) + hashlib.sha256().digest_size
    if len(data) < head or not data.startswith(MAGIC):
        return None
    seal, body = data[len(MAGIC) : head], data[head:]
    if not hmac.compare_digest(seal, _seal(secret, state_sha256, written_by, body)):
        return None
    try:
        objects = pickle.loads(body)  # sealed by this user's key: their own writing
    except Exception:  # noqa: BLE001 - e.g. a class renamed since: replay instead
        return None
    return objects if isinstance(objects, dict) else None
