"""The :class:`ttm.parallel.Executor` protocol on Ray (``pip install -e '.[ray]'``).

What is shared goes into the object store once (``ray.put``); items go in batches of about 10 per
``@ray.remote`` task; results stream back in completion order (``ray.wait``). A task whose worker died is
run again by Ray (``max_retries``); the executor counts those tasks (each task reports its start to a small
actor, :class:`_Starts`). Nothing else is scheduled here.
"""

from __future__ import annotations

import logging
from typing import Any, Callable, Iterator, Sequence

from ttm.parallel import Outcome, batches, run_batch

#: Items per task: large enough to hide the per-task cost; smaller only when there would be fewer than
#: about 4 tasks per CPU of the cluster.
BATCH = 10
#: Times Ray runs a task again after its worker died.
MAX_RETRIES = 3


class RayUnavailable(RuntimeError):
    """Ray is not installed."""


class _Starts:
    """Counts the starts of each task (a Ray actor): a task that starts again was retried after its worker
    died. Ray's public API does not tell a task its attempt number, and its state API needs the dashboard."""

    def __init__(self) -> None:
        self.counts: dict[int, int] = {}

    def start(self, task: int) -> int:
        """This task's attempt number (0 the first time)."""
        attempt = self.counts.get(task, 0)
        self.counts[task] = attempt + 1
        return attempt


def _task(fn: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any], starts: Any, task: int) -> tuple[int, list[Any]]:
    import ray

    return ray.get(starts.start.remote(task)), run_batch(fn, shared, items)


class RayExecutor:
    """Runs batches as Ray tasks on a local Ray or a cluster.

    Args:
        address: None starts a local Ray (``ray.init()``); ``"auto"`` or ``"ray://host:10001"`` or
            ``"host:6379"`` joins a running cluster. When Ray is already initialised (a test's session)
            it is used as it is and left running.
        num_cpus: CPUs of a local Ray (default: the machine's).
        batch: items per task (default: :data:`BATCH`, or fewer for a small sweep on many CPUs).
        max_retries: see :data:`MAX_RETRIES`.

    Raises:
        RayUnavailable: when Ray is not installed.
    """

    def __init__(self, address: str | None = None, *, num_cpus: int | None = None, batch: int | None = None,
                 max_retries: int = MAX_RETRIES):
        try:
            import ray
        except ImportError:
            raise RayUnavailable("Ray is not installed: pip install -e '.[ray]'") from None
        self._ray, self.batch, self.max_retries, self.retried = ray, batch, max_retries, 0
        self._started = not ray.is_initialized()
        if self._started:
            local = {"num_cpus": num_cpus, "include_dashboard": False} if address is None else {}
            ray.init(address=address, logging_level=logging.WARNING, **local)
        self._remote = ray.remote(max_retries=max_retries)(_task)

    def close(self) -> None:
        """Shut Ray down if this executor started it."""
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()

    def __enter__(self) -> "RayExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def map(self, fn: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any]) -> Iterator[Outcome]:
        ray = self._ray
        self.retried = 0
        ref = ray.put(shared)  # once, not once per task
        size = self.batch or max(1, min(BATCH, len(items) // (4 * int(ray.cluster_resources().get("CPU", 1)))))
        starts = ray.remote(num_cpus=0)(_Starts).remote()  # lives in its own process: it survives a killed worker
        pending = {self._remote.remote(fn, ref, [items[i] for i in part], starts, k): part
                   for k, part in enumerate(batches(len(items), size))}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                part = pending.pop(done[0])
                try:
                    attempt, values = ray.get(done[0])
                except ray.exceptions.RayTaskError:  # fn raised: the caller's business, as in every executor
                    raise
                except ray.exceptions.RayError as e:  # retries used up (worker, node or object lost)
                    for i in part:
                        yield Outcome(i, error=f"{type(e).__name__} after {self.max_retries} retries")
                    continue
                self.retried += attempt > 0
                for i, value in zip(part, values):
                    yield Outcome(i, value)
        finally:  # stopped early (an error, ^C): leave no tasks running on the cluster
            for r in pending:
                ray.cancel(r)
            ray.kill(starts)
