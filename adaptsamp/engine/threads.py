"""One thread for the map's linear algebra, as a study's workers have.

The GP's factorisations give the same bits on one thread whatever the
machine, and threaded BLAS on a busy machine spins more than it computes
(a 1,000-point fit: 0.7 s on one thread, over 30 s with threads on a loaded
2-core machine).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
from threadpoolctl import ThreadpoolController, threadpool_limits


@contextmanager
def one_thread() -> Iterator[None]:
    """Run the body with torch and every BLAS/OpenMP pool on one thread."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpool_limits(1):
            yield
    finally:
        torch.set_num_threads(threads)


class OneThread:
    """:func:`one_thread` for calls made many times: the pools are found once, at creation
    (entering then costs 0.1 ms instead of 6), so create it after the imports."""

    def __init__(self) -> None:
        self._pools = ThreadpoolController()

    @contextmanager
    def __call__(self) -> Iterator[None]:
        """Run the body with torch and the pools found on one thread."""
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            with self._pools.limit(limits=1):
                yield
        finally:
            torch.set_num_threads(threads)
