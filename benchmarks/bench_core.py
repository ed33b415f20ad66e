"""Core benchmarks: relate over whole demonstrations, model updates, and inference at scale.

Times are this process's CPU time (``time.process_time``), best of several runs: on a machine shared with
other jobs the wall time measures the load more than the code. Run with ``OPENBLAS_NUM_THREADS=1`` for
the figures of the README (BLAS threads only add CPU time on matrices this small).
"""

from __future__ import annotations

import random
import time

from benchmarks import Row
from ttm.allen import relate_recursive, relation_matrix
from ttm.action import Action
from ttm.demonstration import Demonstration, Segment
from ttm.inference import explain, infer
from ttm.model import TemporalTaskModel


def _demo(rng: random.Random, name: str, n_segments: int, actions: list[str]) -> Demonstration:
    tracks = {}
    for hand in ("left", "right"):
        t, segs = 0.0, []
        for _ in range(n_segments // 2):
            t += rng.choice([0.0, rng.uniform(0, 0.5)])
            d = rng.uniform(0.2, 2.0)
            a = Action.parse(rng.choice(actions))
            segs.append(Segment(t, t + d, a.verb, a.object))
            t += d
        tracks[hand] = tuple(segs)
    return Demonstration(name, tracks)


def _best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def _task_demos(rng: random.Random, n_actions: int, n_demos: int) -> list[Demonstration]:
    """Demonstrations of a task of ``n_actions`` actions: bimanual subtasks (3 actions each, a hold
    containing a chain of two) in random order, with a precedence between every other pair of
    consecutive subtasks, and one or two single-action subtasks to make up the count."""
    k = n_actions // 3
    demos = []
    for d in range(n_demos):
        order = list(range(k))
        rng.shuffle(order)
        for a in range(0, k - 1, 2):  # subtask a before a + 1
            i, j = order.index(a), order.index(a + 1)
            if i > j:
                order[i], order[j] = order[j], order[i]
        t, left, right = 0.0, [], []
        for s in order:
            hold, d1, d2 = rng.uniform(3, 4), rng.uniform(0.8, 1.2), rng.uniform(0.8, 1.2)
            left.append(Segment(t, t + hold, "hold", f"o{s}"))
            right.append(Segment(t + 0.5, t + 0.5 + d1, "lift", f"p{s}"))
            right.append(Segment(t + 0.5 + d1, t + 0.5 + d1 + d2, "pour", f"p{s}"))
            t += hold + rng.uniform(0.5, 1.0)
        for extra in range(n_actions - 3 * k):
            right.append(Segment(t, t + 1.0, "wipe", f"w{extra}"))
            t += 1.5
        demos.append(Demonstration(f"d{d}", {"left": tuple(left), "right": tuple(right)}))
    return demos


def run(quick: bool = False) -> list[Row]:
    rng = random.Random(0)
    rows = []
    # (a) relate over all segment pairs of one 40-segment demonstration
    demo = _demo(rng, "x", 40, [f"a{k} o{k % 7}" for k in range(20)])
    segs = [s for t in demo.tracks.values() for s in t]
    starts, ends = [s.start for s in segs], [s.end for s in segs]
    ours = _best(lambda: relation_matrix(starts, ends), 20)
    ref = _best(lambda: [relate_recursive((s.start, s.end), (u.start, u.end)) for s in segs for u in segs if s is not u], 3)
    speedup = ref / ours
    rows.append(Row("relate 40-segment demo (all 1560 pairs)", f"{ours * 1e3:.2f} ms vs {ref * 1e3:.1f} ms"))
    rows.append(Row("relate speed-up over literal recursion", f"{speedup:.0f}x", ">= 100x", speedup >= 100))
    # (b) add 10,000 demonstrations of 40 segments
    n = 2_000 if quick else 10_000
    actions = [f"{v} o{k}" for k in range(12) for v in ("lift", "hold", "pour", "place")]
    demos = [_demo(rng, f"d{k}", 40, actions) for k in range(n)]
    batched = _best(lambda: TemporalTaskModel().update(demos), 1 if not quick else 2)
    one = TemporalTaskModel()
    t0 = time.process_time()
    for d in demos[: n // 5]:
        one.add(d)
    single = (time.process_time() - t0) / (n // 5)
    rows.append(Row(f"update() with {n} demos x 40 segments (CPU)", f"{batched:.2f} s", "10,000 < 2 s" if n == 10_000 else "", batched < 2 if n == 10_000 else None))
    rows.append(Row("add() one at a time, per demonstration (CPU)", f"{single * 1e6:.0f} us ({single * 1e4:.1f} s per 10k)"))
    # (c) infer and explain at 20, 100 and 300 actions (explain runs inference, then reads the trace)
    targets = {100: 0.005, 300: 0.025}
    for n_actions in (20, 100, 300):
        model = TemporalTaskModel()
        model.update(_task_demos(rng, n_actions, 30))
        t = _best(lambda: infer(model), 5)
        target = targets.get(n_actions)
        rows.append(Row(f"infer, {len(model.actions)} actions (CPU)", f"{t * 1e3:.1f} ms",
                        f"<= {target * 1e3:.0f} ms" if target else "", (t <= target) if target else None))
        a, b = sorted(model.actions)[:2]
        rows.append(Row(f"explain, {len(model.actions)} actions (CPU)", f"{_best(lambda: explain(model, a, b), 5) * 1e3:.1f} ms"))
    return rows


if __name__ == "__main__":
    for r in run():
        print(r)
