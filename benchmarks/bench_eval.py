"""Evaluation benchmark: the paper's 100-scenario motor disassembly evaluation (216 demonstrations each,
inference after every addition: 21,600 inferences per method), target under 60 s on 2 cores.

:func:`ttm.evaluation.evaluate` runs the scenarios in processes (``fork``: the prepared demonstrations and
per-demonstration relation counts are shared, not copied); the benchmark uses 2, the cores of the target,
where ``ttm eval`` uses every core.

On a cluster the same evaluation spreads with an existing engine, because scenarios are independent and
fully determined by ``(dataset, noise, seed, k)`` (the order of scenario k comes from
``default_rng([seed, k])``), so results do not depend on where they run: ``ttm eval --ray [ADDRESS]``
passes a ``tasks.sweep.ray_executor.RayExecutor`` to :func:`ttm.evaluation.evaluate`, which puts the
prepared data into the object store once and runs batches of scenarios as Ray tasks (one scenario is
~0.25 s, so batches amortise the scheduling cost).
"""

from __future__ import annotations

import os
import pathlib
import time

from benchmarks import Row
from ttm.evaluation import evaluate, load_dataset

MOTOR = pathlib.Path(__file__).parents[1] / "tasks" / "motor_disassembly"


def run(quick: bool = False) -> list[Row]:
    """Time the motor disassembly evaluation (100 scenarios; 20 with ``quick``) in at most 2 processes, the
    cores the target is stated for."""
    dataset = load_dataset(MOTOR)
    scenarios = 20 if quick else 100
    workers = min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    ev = evaluate(dataset, scenarios=scenarios, seed=0, workers=workers)
    wall = time.perf_counter() - t0
    steps = scenarios * len(dataset.demonstrations)
    full = scenarios == 100
    ttm = ev.at("ttm", 10)
    return [
        Row(f"motor_disassembly eval, {scenarios} scenarios x {len(dataset.demonstrations)} demos, "
            f"{workers} processes", f"{wall:.1f} s", "< 60 s on 2 cores" if full else "", (wall < 60) if full else None),
        Row("per step (add + 3 methods' inference and scoring)", f"{wall / steps * 1e3 * workers:.2f} ms per core"),
        Row("ttm at 10 demos: recall / scenarios correct", f"{ttm['recall_mean']:.3f} / {ttm['correct_fraction']:.0%}",
            ">= 0.99 / >= 80%", ttm["recall_mean"] >= 0.99 and ttm["correct_fraction"] >= 0.8),
    ]
