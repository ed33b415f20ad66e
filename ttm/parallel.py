"""Executors: run one function over many items, in this process or spread over local processes.

This is the seam through which long runs (learning scenarios, mission sweeps) reach an engine for scale:
an :class:`Executor` maps ``fn(shared, item)`` over items in batches and yields each item's
:class:`Outcome` as its batch finishes (completion order; every outcome carries its item's index, so
callers put results back in item order and get the same result whatever ran them). ``shared`` is sent to
each worker once, not with every item. :class:`LocalExecutor` uses :mod:`concurrent.futures` processes;
``tasks.sweep.ray_executor.RayExecutor`` implements the same protocol on Ray.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Generic, Iterator, Protocol, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")
S = TypeVar("S")


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """One item's result.

    Attributes:
        index: the item's position in the sequence given to :meth:`Executor.map`.
        value: ``fn(shared, item)``, or None when the item was lost.
        error: None, or why the item has no value: its worker died and could not be retried (an exception
            raised by ``fn`` itself is not an outcome: it propagates to the caller).
    """

    index: int
    value: R | None = None
    error: str | None = None


class Executor(Protocol):
    """Runs ``fn(shared, item)`` for every item; see the module docstring.

    Attributes:
        retried: batches the engine ran again after a worker died, counted over the last :meth:`map`.
    """

    retried: int

    def map(self, fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> Iterator[Outcome[R]]: ...


def batches(n: int, size: int) -> list[range]:
    """``range(n)`` cut into consecutive batches of ``size`` (the last may be shorter)."""
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def run_batch(fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> list[R]:
    """``[fn(shared, item) for item in items]``: the body of every executor's task."""
    return [fn(shared, item) for item in items]


_SHARED: dict[str, Any] = {}


def _init_worker(shared: Any) -> None:
    # A forked worker inherits the parent's SIGTERM handler (the command's clean-up of temporary files);
    # the pool ends its workers with SIGTERM, and they must simply end.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _SHARED["shared"] = shared


def _worker_batch(fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> list[Any]:
    return run_batch(fn, _SHARED["shared"], items)


class LocalExecutor:
    """``workers`` processes of this machine (1: in this process, no pool).

    Args:
        workers: processes (default: the machine's cores, at most one per batch).
        batch: items per task (default: about 25 tasks per worker, at most 10 items each: small enough to
            balance the load, large enough to keep the per-task cost down).
    """

    def __init__(self, workers: int | None = None, batch: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        self.batch = batch
        self.retried = 0  # processes that die are not restarted: their items come back as errors

    def batch_size(self, n: int) -> int:
        return self.batch or max(1, min(10, n // (25 * self.workers)))

    def map(self, fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> Iterator[Outcome[R]]:
        parts = batches(len(items), self.batch_size(len(items)))
        workers = min(self.workers, len(parts))
        if workers <= 1:
            for part in parts:
                for i, value in zip(part, run_batch(fn, shared, [items[i] for i in part])):
                    yield Outcome(i, value)
            return
        # fork shares what the parent prepared with the workers for free; elsewhere they get a pickled copy
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                                                      initargs=(shared,))
        try:
            futures = {pool.submit(_worker_batch, fn, [items[i] for i in part]): part for part in parts}
            for future in concurrent.futures.as_completed(futures):
                part = futures[future]
                try:
                    values = future.result()
                except BrokenProcessPool as e:  # a worker died: this batch and the unfinished ones are lost
                    for i in part:
                        yield Outcome(i, error=f"worker process died ({e})")
                    continue
                for i, value in zip(part, values):
                    yield Outcome(i, value)
        finally:  # stopped early (an error, ^C): drop the batches not yet started
            pool.shutdown(wait=True, cancel_futures=True)
