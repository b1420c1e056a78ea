"""Where batch tasks run: a local process pool, or a Dask ``distributed`` cluster.

Both take picklable tasks and a top-level task function and yield each outcome as it completes.
A worker that dies does not lose the batch: the local pool reruns the tasks that were in flight
one per fresh process, so that only the task that kills its process is reported as crashed; Dask
retries a task on another worker and then reports it as crashed (``KilledWorker``).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    name: str

    def run(
        self, fn: Callable[[T], R], tasks: list[T], crashed: Callable[[T, str], R]
    ) -> Iterator[R]:
        """Yield ``fn(task)`` for every task, in completion order; ``crashed(task, why)`` for a
        task whose worker died."""
        ...

    def close(self) -> None: ...


#: How often a worker checks that the batch that started it is still alive (s).
PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Pool initializer: end this worker when its parent dies, whatever killed it (a worker
    re-parented to init would otherwise idle for ever).

    A forked worker inherits the batch's handlers, which turn SIGTERM and Ctrl-C into
    ``KeyboardInterrupt``; the pool's worker loop would catch that as a task's error and take
    the next task. So SIGTERM ends a worker at once, as ``Process.terminate`` means, and Ctrl-C
    is left to the batch, which ends its workers itself.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (an interrupted batch)."""
    processes = list(getattr(pool, "_processes", {}).values())
    for process in processes:
        if process.is_alive():
            process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.join(timeout=5.0)
        if process.is_alive():
            process.kill()


class LocalPool:
    """``concurrent.futures.ProcessPoolExecutor`` with ``workers`` processes (fork start).

    Workers exit within ``PARENT_POLL_S`` when the batch process dies, and an interrupted
    batch (Ctrl-C, SIGTERM) ends them before it returns.
    """

    def __init__(self, workers: int) -> None:
        self.workers = max(1, workers)
        self.name = f"local pool, {self.workers} worker(s)"

    def run(
        self, fn: Callable[[T], R], tasks: list[T], crashed: Callable[[T, str], R]
    ) -> Iterator[R]:
        pending = list(tasks)
        broken: list[T] = []
        pool = self._pool(self.workers)
        try:
            futures: dict[Future[R], T] = {pool.submit(fn, t): t for t in pending}
            while futures:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in done:
                    task = futures.pop(future)
                    try:
                        yield future.result()
                    except BrokenProcessPool:
                        broken.append(task)
        except BaseException:
            _stop(pool)
            raise
        pool.shutdown(wait=True)
        # A dead worker breaks the whole pool; rerun what was in flight, one task a process.
        for task in broken:
            solo = self._pool(1)
            try:
                yield solo.submit(fn, task).result()
            except BrokenProcessPool:
                yield crashed(task, "worker process died")
            except BaseException:
                _stop(solo)
                raise
            solo.shutdown(wait=True)

    @staticmethod
    def _pool(workers: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=workers, mp_context=mp.get_context("fork"),
            initializer=_exit_with_parent, initargs=(os.getpid(),),
        )  # fmt: skip

    def close(self) -> None:
        return None


class DaskExecutor:
    """Tasks submitted to a Dask ``distributed`` scheduler (an address, or a ``LocalCluster``)."""

    def __init__(self, scheduler: str | None = None, local_workers: int | None = None) -> None:
        from distributed import Client, LocalCluster

        self._cluster = None
        if scheduler is not None:
            self.client = Client(scheduler)
            self.name = f"dask scheduler {scheduler}"
        else:
            n = max(1, local_workers or 1)
            self._cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self._cluster)
            self.name = f"dask LocalCluster, {n} worker(s)"

    def run(
        self, fn: Callable[[T], R], tasks: list[T], crashed: Callable[[T, str], R]
    ) -> Iterator[R]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        futures = {self.client.submit(fn, t, pure=False): t for t in tasks}
        for future in as_completed(futures):
            try:
                yield future.result()
            except KilledWorker:
                yield crashed(futures[future], "worker process died (Dask KilledWorker)")

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
