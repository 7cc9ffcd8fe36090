"""Where runs execute: a registry of name -> factory of a ``concurrent.futures`` Executor.

The runner only submits :func:`adaptsamp.study.worker.run_one` and waits on
futures, so it knows nothing of processes or clusters. A factory takes the
requested ``jobs`` and ``scheduler`` and returns a context manager that opens
the executor, yields it, and releases it (joins the pool, closes the client).
Everything a factory can reject it rejects before it yields, so a bad
executor setting fails before anything is written. Left by an exception (an
interrupted study), a context manager abandons the runs still in flight
rather than wait for them: the local pool ends its workers.

An executor that runs the runs in the calling process says so with a true
``shares_process`` attribute; the runner then need not ship components to it.
One that can end its runs in flight at once has an ``abandon()`` method; the
runner calls it when an interrupt's grace period is over, so that it can tell
exactly which of them finished.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import AbstractContextManager, contextmanager
from typing import Any, TypeVar

from adaptsamp.config.errors import ConfigError
from adaptsamp.registry import Registry, UnknownNameError

T = TypeVar("T")

#: Opens an executor for (jobs, scheduler).
EXECUTORS: Registry[AbstractContextManager[Executor]] = Registry(
    "executor", context=("jobs", "scheduler")
)

#: BLAS / OpenMP libraries read these when a worker loads them, before any code runs.
THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 10


def available_cores() -> int:
    """Cores this process may use (its CPU affinity where the OS reports one)."""
    if hasattr(os, "process_cpu_count"):
        return os.process_cpu_count() or 1
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


@contextmanager
def single_threaded_env() -> Iterator[None]:
    """Set the thread-count variables to 1 for the processes started inside the block.

    Spawned workers copy the parent's environment when they start; the
    parent's own values are restored on exit.
    """
    saved = {k: os.environ.get(k) for k in THREAD_ENV}
    os.environ.update(dict.fromkeys(THREAD_ENV, "1"))
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _start_context() -> multiprocessing.context.BaseContext:
    # Forking a parent that has run torch can deadlock; forkserver forks from a clean
    # server that imported the worker module once, so workers start in milliseconds.
    if sys.platform != "win32" and "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["adaptsamp.study.worker"])
        _start_forkserver(ctx)
        return ctx
    return multiprocessing.get_context("spawn")


def _start_forkserver(ctx: multiprocessing.context.ForkServerContext) -> None:
    """Start the fork server now, SIGINT blocked in it and in the workers it forks, and
    wait until it is ready.

    The server spends seconds importing the worker module before it ignores
    SIGINT: a Ctrl-C to the terminal's process group in that time would kill it
    with a traceback (CPython's resource tracker starts the same way). And a
    pool worker requested while the server is still busy would be forked after
    an interrupt had ended the study, and fail, with a traceback, to attach to
    its pool's queues: one process forked and joined here waits that out.
    """
    from multiprocessing import forkserver, resource_tracker

    # The tracker unblocks SIGINT after starting itself: start it first.
    resource_tracker.ensure_running()
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    ready = ctx.Process(target=os.getpid, name="adaptsamp-forkserver-ready")
    ready.start()
    ready.join()


@EXECUTORS.register("process", description="a local process pool, one torch thread per worker")
@contextmanager
def process_pool(jobs: int | None, scheduler: str | None) -> Iterator[Executor]:
    """``jobs`` worker processes (default: every available core).

    Workers re-import the calling script, as any ``multiprocessing`` pool's
    do, so a script read from standard input cannot start them: refused.
    """
    from adaptsamp.study.registrations import STDIN_SCRIPT, main_module_source
    from adaptsamp.study.worker import init_pool_worker

    if scheduler is not None:
        raise ConfigError("--scheduler: only the dask executor takes a scheduler address")
    if main_module_source() == STDIN_SCRIPT:
        raise ConfigError(
            "executor 'process': its workers re-import the main script, and a script "
            "read from standard input cannot be; save it to a file and run that, or "
            "use executor='serial' (--executor serial)"
        )
    ctx = _start_context()
    # Workers watch the read end and exit when this process's write end closes.
    parent_alive, alive = ctx.Pipe(duplex=False)
    try:
        with single_threaded_env():
            pool = ProcessPoolExecutor(
                max_workers=jobs or available_cores(),
                mp_context=ctx,
                initializer=init_pool_worker,
                initargs=(parent_alive,),
            )
        pool.abandon = lambda: end_workers(pool)  # type: ignore[attr-defined]
        try:
            yield pool
        except BaseException:
            end_workers(pool)
            raise
        pool.shutdown(wait=True)
    finally:
        alive.close()
        parent_alive.close()


def end_workers(pool: ProcessPoolExecutor) -> None:
    """Abandon the runs in flight: cancel what waits, kill the workers, join them.

    A killed worker leaves nothing that outlives it but its run's temporary
    file, which the next study on the directory removes.
    """
    kill = getattr(pool, "kill_workers", None)  # Python >= 3.14
    if kill is not None:
        kill()
    else:
        # Before shutdown(), which forgets them; the pool then sees them die and
        # fails their futures, and shutdown() joins it.
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.kill()
    pool.shutdown(wait=True, cancel_futures=True)


class InlineExecutor(Executor):
    """Runs each submitted call at once, in the calling thread (the ``serial`` executor).

    An interrupt (Ctrl-C, SIGTERM) reaches the run itself, so a long run stops
    at once and is abandoned.
    """

    shares_process = True

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        """Call ``fn(*args, **kwargs)`` now; its result or exception is in the future."""
        future: Future[T] = Future()
        future.set_running_or_notify_cancel()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:
            future.set_exception(err)
        return future


@EXECUTORS.register("serial", description="one run at a time in this process (debugging)")
@contextmanager
def serial(jobs: int | None, scheduler: str | None) -> Iterator[Executor]:
    """Runs in this process, one at a time: no start-up cost; ``jobs`` is ignored.

    In the calling thread: ``execute`` pins torch to one thread process-wide,
    which is only safe while no other run shares the process.
    """
    if scheduler is not None:
        raise ConfigError("--scheduler: only the dask executor takes a scheduler address")
    yield InlineExecutor()


@EXECUTORS.register("dask", description="a Dask distributed cluster (pip install adaptsamp[dask])")
@contextmanager
def dask_cluster(jobs: int | None, scheduler: str | None) -> Iterator[Executor]:
    """The cluster at ``scheduler`` (``tcp://host:port``); it decides the parallelism.

    Start its workers with one thread each (``dask worker ADDRESS --nthreads 1``):
    runs sharing a process would share torch's process-wide thread setting.
    The study directory must be on a filesystem every worker can write to.
    """
    if scheduler is None:
        raise ConfigError(
            "--scheduler: the dask executor needs a scheduler address (tcp://host:port)"
        )
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError(
            "--executor dask: needs dask.distributed (pip install 'adaptsamp[dask]')"
        ) from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    try:
        _warn_if_threaded(client)
        # pure=False: a run is a side effect (its file), never a cached value.
        yield client.get_executor(pure=False)
    finally:
        client.close()


def _warn_if_threaded(client: object) -> None:
    threads = client.nthreads()  # type: ignore[attr-defined]
    if any(n > 1 for n in threads.values()):
        print(
            "adaptsamp: warning: dask workers with more than one thread run several runs "
            "in one process; start them with --nthreads 1 for bit-identical runs",
            file=sys.stderr,
        )


def open_executor(
    name: str, jobs: int | None = None, scheduler: str | None = None
) -> AbstractContextManager[Executor]:
    """The context manager of executor ``name``; unknown names list the known ones.

    Raises:
        ConfigError: For an unknown name or a ``jobs`` below 1.
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ConfigError(f"--jobs: must be a whole number >= 1, got {jobs!r}")
    try:
        EXECUTORS.entry(name)
    except UnknownNameError as err:
        raise ConfigError(f"--executor: {err}") from None
    return EXECUTORS.build(name, jobs=jobs, scheduler=scheduler)
