"""Helpers of the live-map tests: sessions to show, event streams read with timeouts, and
commands run in processes of their own that are always ended."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import pytest
import torch

from adaptsamp import Session
from adaptsamp.fields import FIELDS
from tests.conftest import small_study

BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)


def field():
    """The Wi-Fi field the sessions are told from."""
    return FIELDS.build({"name": "wifi", "source": [4.0, 7.0]}, bounds=BOUNDS)


def step(session: Session, robot: int = 0, gen: torch.Generator | None = None) -> tuple:
    """One ask and its tell; the ``(x, y, value)`` told."""
    target = session.ask(robot)
    value = float(field()(target, generator=gen or torch.Generator().manual_seed(robot)))
    x, y = target.tolist()
    session.tell(robot, x, y, value)
    return x, y, value


@pytest.fixture
def session() -> Session:
    """A one-robot RW session that has measured once."""
    s = Session.from_config(small_study(["RW"], ["MaxVar"]))
    step(s)
    return s


def get_json(url: str) -> dict[str, Any]:
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.loads(response.read())


class EventStream:
    """The messages of ``/events``, read by a thread of its own; :meth:`next` waits at most
    ``timeout`` seconds for the next one."""

    def __init__(self, url: str) -> None:
        self.response = urllib.request.urlopen(url + "events", timeout=10)
        self.messages: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        try:
            for line in self.response:
                if line.startswith(b"data: "):
                    self.messages.put(json.loads(line[6:]))
        except OSError:
            pass
        self.messages.put(None)  # the stream ended

    def next(self, timeout: float = 10.0) -> dict[str, Any] | None:
        return self.messages.get(timeout=timeout)

    def close(self) -> None:
        """Once the server has ended the stream (closing it while the thread reads would wait
        for the read's timeout)."""
        self.thread.join(timeout=30)
        self.response.close()


class Command:
    """``python -m adaptsamp ARGS`` in a process group of its own, its output read by threads,
    ended (SIGKILL) if still running when the test ends."""

    def __init__(self, *args: str, cwd: Path | None = None) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "adaptsamp", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            cwd=cwd,
        )
        self.out: queue.Queue[str] = queue.Queue()
        self.err: queue.Queue[str] = queue.Queue()
        for stream, lines in ((self.proc.stdout, self.out), (self.proc.stderr, self.err)):
            threading.Thread(target=self._lines, args=(stream, lines), daemon=True).start()

    @staticmethod
    def _lines(stream: IO[str], lines: queue.Queue[str]) -> None:
        for line in stream:
            lines.put(line)

    def line(self, where: str = "out", containing: str = "", timeout: float = 120.0) -> str:
        """The next line of stdout (``where="err"``: stderr) holding ``containing``."""
        lines = self.out if where == "out" else self.err
        while True:
            try:
                line = lines.get(timeout=timeout)
            except queue.Empty:
                raise AssertionError(f"no line with {containing!r} in {timeout} s") from None
            if containing in line:
                return line.strip()

    def interrupt(self, timeout: float = 60.0) -> int:
        """Ctrl-C (SIGINT to its process group); its exit code."""
        os.killpg(self.proc.pid, signal.SIGINT)
        return self.proc.wait(timeout=timeout)

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=30)


@pytest.fixture
def command() -> Iterator[Any]:
    started: list[Command] = []

    def start(*args: str, cwd: Path | None = None) -> Command:
        started.append(Command(*args, cwd=cwd))
        return started[-1]

    yield start
    for c in started:
        c.kill()
