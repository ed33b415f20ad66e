"""Model memory at scale, end to end: it grows with the action pairs observed together, not with actions².

Each case runs what ``ttm learn demos.json -o model.json`` runs (read the demonstrations, learn, write the
model file) and then reads the model back (``TemporalTaskModel.load``, as ``ttm infer`` does). Times are
wall time (``time.perf_counter``) of an untraced run; the peak memory is that of :mod:`tracemalloc` (numpy
reports its arrays to it) in a second, traced run of the same steps: the most the steps held at once beyond
what was held before them, not the process's resident size.
"""

from __future__ import annotations

import pathlib
import random
import tempfile
import time
import tracemalloc

from benchmarks import Row
from ttm.demonstration import Demonstration, Segment, load_demonstrations, save_demonstrations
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


def _steps(demo_file: pathlib.Path, model_file: pathlib.Path, peaks: list[int]) -> tuple[TemporalTaskModel, list[float]]:
    """``ttm learn`` (read, learn, save) and then ``load``: the model read back and each step's wall time (s);
    the traced peaks of learning and of loading are appended to ``peaks`` (0 when not tracing)."""
    times = [time.perf_counter()]
    demos = load_demonstrations(demo_file)
    times.append(time.perf_counter())
    model = TemporalTaskModel()
    model.update(demos)
    times.append(time.perf_counter())
    model.save(model_file)
    times.append(time.perf_counter())
    del model, demos
    peaks.append(tracemalloc.get_traced_memory()[1])
    if tracemalloc.is_tracing():
        tracemalloc.reset_peak()
    loaded = TemporalTaskModel.load(model_file)
    times.append(time.perf_counter())
    peaks.append(tracemalloc.get_traced_memory()[1])
    return loaded, [b - a for a, b in zip(times[:-1], times[1:])]


def _end_to_end(demos: list[Demonstration]) -> tuple[TemporalTaskModel, list[float], list[int], int]:
    """The model read back, the wall time of each step (read, learn, save, load), the peak memory of
    ``ttm learn`` and of loading (bytes, a traced second run) and the model file's size (bytes)."""
    with tempfile.TemporaryDirectory() as folder:
        demo_file, model_file = pathlib.Path(folder) / "demos.json", pathlib.Path(folder) / "model.json"
        save_demonstrations(demos, demo_file)
        model, seconds = _steps(demo_file, model_file, [])
        size = model_file.stat().st_size
        peaks: list[int] = []
        tracemalloc.start()
        _steps(demo_file, model_file, peaks)
        tracemalloc.stop()
    return model, seconds, peaks, size


def _rows(label: str, seconds: list[float], peaks: list[int], size: int, edges: int, limit: float | None,
          memory: float | None) -> list[Row]:
    learn = sum(seconds[:3])
    target = f"< {limit:g} s" + (f", < {memory / 2**30:g} GiB" if memory else "") if limit else ""
    met = (learn < limit and (memory is None or peaks[0] < memory)) if limit else None
    return [
        Row(f"{label}: ttm learn end to end (read + learn + save)", f"{learn:.2f} s", target, met),
        Row("  read / learn / save, wall", " / ".join(f"{t:.2f}" for t in seconds[:3]) + " s"),
        Row("  load the model back (as ttm infer)", f"{seconds[3]:.2f} s"),
        Row("  peak memory of ttm learn / of load (tracemalloc)", " / ".join(f"{p / 2**20:.0f}" for p in peaks) + " MiB"),
        Row("  model file", f"{size / 1e6:.1f} MB, {edges} edges ({size / max(edges, 1):.0f} B each)"),
    ]


def run(quick: bool = False) -> list[Row]:
    rows = []
    n = 500 if quick else 2_000
    model, seconds, peaks, size = _end_to_end(simultaneous(n))
    full = n == 2_000
    rows += _rows(f"{n} simultaneous segments ({n * (n - 1) // 2} pairs)", seconds, peaks, size, n * (n - 1) // 2,
                  10 if full else None, None)
    demos, segments = (300, 10) if quick else (3_000, 10)
    model, seconds, peaks, size = _end_to_end(distinct(demos, segments))
    full = demos * segments == 30_000
    rows += _rows(f"{len(model.actions)} distinct actions, {demos} demos x {segments}", seconds, peaks, size,
                  demos * segments * (segments - 1) // 2, 20 if full else None, 2**30 if full else None)
    t0 = time.perf_counter()
    structure = infer(model, support=0.0)  # every action is in one demonstration: keep them all
    rows.append(Row(f"  infer per component ({len(model.components())} components, {len(structure.subtasks)} subtasks)",
                    f"{time.perf_counter() - t0:.2f} s"))
    return rows


if __name__ == "__main__":
    for r in run():
        print(r)
