"""Demonstrations from a task spec: the valid variants (orders x hand assignments x discrete time
choices), one demonstration per variant with sampled times, the check that a demonstration meets the spec,
and the ground-truth structure.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Iterator, Mapping, Sequence

import networkx as nx
import numpy as np

from ttm.allen import relate
from ttm.demonstration import Demonstration, Segment
from ttm.errors import SpecError
from ttm.structure import Subtask, TaskStructure, subtask_kind
from ttm.synthetic.network import _duration_variants, _network, _precedence_graph, _sample_times, _threads
from ttm.synthetic.orders import hand_assignments, orderings
from ttm.synthetic.spec import TaskSpec


@dataclass(frozen=True)
class Variant:
    """One valid way to perform the task, up to the continuous times.

    Attributes:
        order: subtask names in execution order.
        hands: per subtask, action name -> hand.
        durations: per subtask, the discrete duration choice of each action (None: sampled).
        pauses: the discrete pause choice before each subtask but the first (None: sampled).
    """

    order: tuple[str, ...]
    hands: Mapping[str, Mapping[str, str]]
    durations: Mapping[str, tuple[float | None, ...]]
    pauses: tuple[float | None, ...]


def variants(spec: TaskSpec) -> Iterator[Variant]:
    """Every valid variant: orders x hand assignments x discrete time choices, in a fixed order."""
    names = [s.name for s in spec.subtasks]
    hands = [hand_assignments(spec, n) for n in names]
    durs = [_duration_variants(s) for s in spec.subtasks]
    pauses = list(itertools.product(*[spec.pause.choices or (None,)] * (len(names) - 1)))
    for order in orderings(spec):
        for h in itertools.product(*hands):
            for dv in itertools.product(*durs):
                for p in pauses:
                    yield Variant(order, dict(zip(names, h)), dict(zip(names, dv)), p)


def count_valid(spec: TaskSpec) -> int:
    """The size of the valid set: orders x hand assignments x discrete time choices."""
    per_subtask = [len(hand_assignments(spec, s.name)) * len(_duration_variants(s)) for s in spec.subtasks]
    pauses = len(spec.pause.choices or (None,)) ** (len(spec.subtasks) - 1)
    return len(orderings(spec)) * math.prod(per_subtask) * pauses


def random_variant(spec: TaskSpec, rng: np.random.Generator, order: Sequence[str] | None = None) -> Variant:
    """A uniformly drawn valid variant (with ``order`` given, one of that order).

    Raises:
        SpecError: for an order that is not one of the subtasks each once, or that the precedence does not
            admit.
    """
    admissible = orderings(spec)
    if order is None:
        order = admissible[int(rng.integers(len(admissible)))]
    elif sorted(order) != sorted(s.name for s in spec.subtasks):
        raise SpecError(f"order {' -> '.join(order)}: need each of the subtasks {', '.join(s.name for s in spec.subtasks)} once")
    elif tuple(order) not in admissible:
        raise SpecError(f"order {' -> '.join(order)} violates the precedence {spec.precedence}")
    hands, durs = {}, {}
    for s in spec.subtasks:
        options = hand_assignments(spec, s.name)
        hands[s.name] = options[int(rng.integers(len(options)))]
        durs[s.name] = tuple(float(rng.choice(a.duration.choices)) if a.duration.choices else None for a in s.actions)
    pauses = tuple(float(rng.choice(spec.pause.choices)) if spec.pause.choices else None for _ in order[1:])
    return Variant(tuple(order), hands, durs, pauses)


def demonstrate(spec: TaskSpec, variant: Variant, rng: np.random.Generator, name: str) -> Demonstration:
    """One demonstration of ``variant``, its continuous times drawn from ``rng`` (rounded to 1 ms).

    Raises:
        SpecError: when a stated relation is not recognised by relate() in the result (durations too short
            for the margin).
    """
    tracks: dict[str, list[Segment]] = {h: [] for h in spec.hands}
    cursor = 0.0
    for k, sname in enumerate(variant.order):
        s = spec.subtask(sname)
        if k:
            pause = variant.pauses[k - 1]
            cursor += pause if pause is not None else float(rng.uniform(*spec.pause.bounds))
        times = _sample_times(_network(spec, s, variant.durations[sname], sname), rng)[:-1]
        times = np.round(cursor + times - times.min(), 3)
        for k2, a in enumerate(s.actions):
            tracks[variant.hands[sname][a.name]].append(Segment(float(times[2 * k2]), float(times[2 * k2 + 1]), a.verb, a.object))
        cursor = float(times.max())
    demo = Demonstration(name=name, tracks={h: tuple(sorted(segs)) for h, segs in tracks.items()})
    bad = violations(spec, demo)
    if bad:
        raise SpecError(f"{name}: generated times do not show the stated relations at margin {spec.margin}: {bad[0]}")
    return demo


def violations(spec: TaskSpec, demo: Demonstration) -> list[str]:
    """The constraints of ``spec`` that ``demo`` breaks, as readable lines (empty when it is valid).

    Each subtask is assumed performed once: its window spans the actions only it has, and an action several
    subtasks share is taken as its occurrence overlapping that window most. Constraints are checked between
    those occurrences, precedence between the windows.
    """
    segments = [s for _, s in demo.segments]
    owners: dict[str, int] = {}
    for s in spec.subtasks:
        for a in s.actions:
            owners[a.name] = owners.get(a.name, 0) + 1
    windows: dict[str, tuple[float, float]] = {}
    problems = []
    for s in spec.subtasks:
        own = [seg for seg in segments if owners.get(seg.action) == 1 and seg.action in {a.name for a in s.actions}]
        lo = min((x.start for x in own), default=-math.inf)
        hi = max((x.end for x in own), default=math.inf)
        found: dict[str, Segment] = {}
        for a in s.actions:
            cands = [seg for seg in segments if seg.action == a.name]
            if not cands:
                problems.append(f"subtask {s.name!r}: action {a.name!r} missing")
                continue
            found[a.name] = max(cands, key=lambda x: (min(x.end, hi) - max(x.start, lo), -x.start))
        if found:
            windows[s.name] = (min(x.start for x in found.values()), max(x.end for x in found.values()))
        for c in s.constraints:
            if c.source in found and c.target in found:
                x, y = found[c.source], found[c.target]
                got = relate((x.start, x.end), (y.start, y.end), spec.margin)
                if got is not c.relation:
                    problems.append(f"subtask {s.name!r}: {c.source} {got} {c.target}, expected {c.relation}")
    for a, b in spec.precedence:
        if a in windows and b in windows and not windows[a][1] < windows[b][0]:
            problems.append(f"subtask {a!r} is not before subtask {b!r}")
    return problems


def valid_demonstrations(spec: TaskSpec, seed: int = 0) -> Iterator[Demonstration]:
    """Every valid demonstration (one per :func:`variants` item), continuous times seeded per item."""
    for i, v in enumerate(variants(spec)):
        yield demonstrate(spec, v, np.random.default_rng([seed, i]), f"{spec.name}_{i:03d}")


def sample_demonstrations(spec: TaskSpec, n: int, seed: int = 0) -> list[Demonstration]:
    """``n`` demonstrations of uniformly drawn variants (with repetition), seeded."""
    rng = np.random.default_rng(seed)
    return [demonstrate(spec, random_variant(spec, rng), rng, f"{spec.name}_{i:03d}") for i in range(n)]



def ground_truth(spec: TaskSpec) -> TaskStructure:
    """The structure perfect inference would give for ``spec``.

    Its subtasks are the spec's (ids ``S1``.. in spec order, names the spec's subtask names), each with its
    stated relations written with basic relations; its precedence is the transitive reduction of the spec's.
    """
    ids = {s.name: f"S{i + 1}" for i, s in enumerate(spec.subtasks)}
    subtasks = []
    for s in spec.subtasks:
        threads = tuple(_threads(s))
        rels = tuple(c.basic() for c in s.constraints)
        subtasks.append(Subtask(ids[s.name], s.name, tuple(sorted(a.name for a in s.actions)), threads,
                                subtask_kind(len(threads)), rels))
    reduction = nx.transitive_reduction(_precedence_graph(spec))
    return TaskStructure(tuple(subtasks), tuple(sorted((ids[a], ids[b]) for a, b in reduction.edges)))
