"""Sweep benchmark: mission throughput on 1, 2 and 4 local workers and on a local Ray of 2 CPUs (target:
Ray's overhead within 15% of 2 workers), and the robot's measured robustness: the success rate of 1,000
random scenes with 2-8 objects and its failure reasons.

Every throughput configuration runs the same 200 random missions (seed 0, the generator's 2-10 objects).
Ray's start-up (``ray.init``, seconds) is reported apart from its throughput: a nightly sweep pays it
once, and a cluster is already running. Without Ray installed its rows say so. Each figure is also
printed to stderr as soon as it is measured (the whole benchmark runs for an hour on 2 cores).
"""

from __future__ import annotations

import logging
import sys
import time

from benchmarks import Row
from tasks.sweep.stats import statistics
from tasks.sweep.sweep import Parameters, plan_sweep, run_sweep
from ttm.parallel import LocalExecutor


def _measured(row: Row) -> Row:
    print(f"  {row.name}: {row.value}", file=sys.stderr, flush=True)
    return row


def _throughput(plan, executor) -> tuple[float, float]:
    """Missions per second and the success rate of the plan run by ``executor``."""
    t0 = time.perf_counter()
    sweep = run_sweep(plan, executor)
    return len(plan.missions) / (time.perf_counter() - t0), statistics(sweep.records).overall.rate


def throughput(n: int = 200) -> list[Row]:
    """Missions per second of the same ``n`` random missions on 1, 2 and 4 local workers and a local Ray."""
    plan = plan_sweep(Parameters(n, seed=0))
    rows, rates = [], {}
    for workers in (1, 2, 4):
        rates[workers], success = _throughput(plan, LocalExecutor(workers))
        rows.append(_measured(Row(f"{n} random missions, {workers} local worker(s)", f"{rates[workers]:.2f} missions/s",
                                  "" if workers > 1 else f"success {success:.0%}")))
    try:
        import ray
    except ImportError:
        return rows + [Row("local Ray, 2 CPUs", "not measured: Ray is not installed (pip install -e '.[ray]')")]
    from tasks.sweep.ray_executor import RayExecutor

    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    start = time.perf_counter() - t0
    try:
        on_ray, _ = _throughput(plan, RayExecutor())
    finally:
        ray.shutdown()
    ratio = on_ray / rates[2]
    return rows + [_measured(Row(f"{n} random missions, local Ray on 2 CPUs", f"{on_ray:.2f} missions/s (start-up {start:.1f} s)")),
                   Row("Ray throughput / 2 local workers", f"{ratio:.2f}", ">= 0.85", ratio >= 0.85)]


def robustness(n: int = 1000) -> list[Row]:
    """The success rate of ``n`` random scenes with 2-8 objects on 2 workers, and why missions failed."""
    t0 = time.perf_counter()
    sweep = run_sweep(plan_sweep(Parameters(n, (2, 8), seed=0)), LocalExecutor(2))
    wall = time.perf_counter() - t0
    s = statistics(sweep.records)
    lo, hi = s.overall.interval
    return [_measured(Row(f"{n} random scenes, 2-8 objects: success (95% Wilson)",
                          f"{s.overall.successes}/{n} = {s.overall.rate:.1%} ({lo:.1%}-{hi:.1%})")),
            Row("  failed missions by first reason", ", ".join(f"{r} {len(rs)}" for r, rs in s.reasons) or "none"),
            Row("  by object count", " ".join(f"{k}:{r.rate:.0%}" for k, r in s.by_objects.items())),
            Row("  wall time on 2 workers", f"{wall:.0f} s")]


def run(quick: bool = False) -> list[Row]:
    return throughput(20 if quick else 200) + robustness(50 if quick else 1000)
