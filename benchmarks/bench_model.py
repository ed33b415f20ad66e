"""Model memory at scale: it grows with the action pairs observed together, not with actions².

Learning time is measured without tracing; the peak memory of learning, with :mod:`tracemalloc` (numpy
reports its arrays to it), in a second run.
"""

from __future__ import annotations

import random
import time
import tracemalloc

from benchmarks import Row
from ttm.demonstration import Demonstration, Segment
from ttm.inference import infer
from ttm.model import TemporalTaskModel


def simultaneous(n: int) -> list[Demonstration]:
    """One demonstration of ``n`` simultaneous segments of distinct actions (one track each)."""
    return [Demonstration("simultaneous", {f"t{k}": (Segment(0.0, 1.0, "hold", f"o{k}"),) for k in range(n)})]


def distinct(n_demos: int, per_demo: int, seed: int = 0) -> list[Demonstration]:
    """``n_demos`` demonstrations of ``per_demo`` segments on two hands, every segment a new action."""
    rng, demos, k = random.Random(seed), [], 0
    for d in range(n_demos):
        tracks = {}
        for hand in ("left", "right"):
            t, segs = rng.uniform(0, 1), []
            for _ in range(per_demo // 2):
                dur = rng.uniform(0.5, 2.0)
                segs.append(Segment(t, t + dur, "use", f"o{k}"))
                k, t = k + 1, t + dur + rng.uniform(0, 0.5)
            tracks[hand] = tuple(segs)
        demos.append(Demonstration(f"d{d}", tracks))
    return demos


def _learn(demos: list[Demonstration]) -> tuple[TemporalTaskModel, float, float]:
    """The model, the learning time (s) and the peak memory of learning (bytes, a traced second run)."""
    t0 = time.perf_counter()
    model = TemporalTaskModel()
    model.update(demos)
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    TemporalTaskModel().update(demos)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return model, seconds, peak


def run(quick: bool = False) -> list[Row]:
    rows = []
    n = 500 if quick else 2_000
    model, seconds, peak = _learn(simultaneous(n))
    pairs = n * (n - 1) // 2
    rows.append(Row(f"learn {n} simultaneous segments ({pairs} pairs)", f"{seconds:.2f} s", "2,000 < 10 s" if n == 2_000 else "",
                    seconds < 10 if n == 2_000 else None))
    rows.append(Row(f"  model memory / peak while learning", f"{model.nbytes / 2**20:.0f} / {peak / 2**20:.0f} MiB"))
    demos, segments = (300, 10) if quick else (3_000, 10)
    model, seconds, peak = _learn(distinct(demos, segments))
    big = demos * segments == 30_000
    rows.append(Row(f"learn {len(model.actions)} distinct actions, {demos} demos x {segments}", f"{seconds:.2f} s",
                    "30,000 < 20 s" if big else "", seconds < 20 if big else None))
    rows.append(Row("  peak memory while learning", f"{peak / 2**20:.0f} MiB", "30,000 < 1 GiB" if big else "",
                    peak < 2**30 if big else None))
    t0 = time.perf_counter()
    structure = infer(model, support=0.0)  # every action is in one demonstration: keep them all
    rows.append(Row(f"  infer per component ({len(model.components())} components, {len(structure.subtasks)} subtasks)",
                    f"{time.perf_counter() - t0:.2f} s"))
    return rows


if __name__ == "__main__":
    for r in run():
        print(r)
