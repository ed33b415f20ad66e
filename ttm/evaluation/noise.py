"""Noise applied to a dataset once, before the scenarios: jittered boundaries, dropped and spurious segments,
and erroneous demonstrations that violate one true constraint."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Sequence

import numpy as np

from ttm.allen import RELATIONS
from ttm.action import Action
from ttm.demonstration import Demonstration, Segment
from ttm.errors import InputError
from ttm.files import at, number
from ttm.structure import FixedRelation
from ttm.synthetic import Dataset, SpecError, TaskSpec, demonstrate, random_variant


NOISE_LIMITS = {"jitter": 10.0, "drop": 1.0, "spurious": 10.0, "errors": 1.0}
"""The largest value of each noise parameter."""
NOISE_REASONS = {
    "jitter": "seconds of boundary noise; 10 s already scrambles every demonstration",
    "drop": "a probability", "errors": "a fraction",
    "spurious": "extra segments per segment; 10 drowns the demonstrations and larger rates only cost time",
}


@dataclass(frozen=True)
class Noise:
    """Corruption of demonstrations, applied once and identically for all methods.

    Attributes:
        jitter: standard deviation (s) of a Gaussian shift of every segment boundary.
        drop: probability that a segment is left out.
        spurious: expected number of extra segments per segment (a random action of the dataset, 0.5-2 s,
            put into a free gap of a random track).
        errors: the fraction of demonstrations replaced by erroneous ones that violate one true
            constraint (a subtask relation changed to another realisable one, or a subtask order reversed).
    """

    jitter: float = 0.0
    drop: float = 0.0
    spurious: float = 0.0
    errors: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            with at("noise", InputError):
                number(v, f.name, 0)
            if v > NOISE_LIMITS[f.name]:
                raise InputError(f"noise {f.name} must be at most {NOISE_LIMITS[f.name]:g}, got {v!r} ({NOISE_REASONS[f.name]})")

    @property
    def any(self) -> bool:
        """Whether any corruption is asked for."""
        return any(getattr(self, f.name) > 0 for f in fields(self))

    @classmethod
    def parse(cls, text: str) -> "Noise":
        """``"jitter=0.1,drop=0.05,errors=0.1"`` (any subset, comma separated).

        Raises:
            InputError: naming the bad item and the valid keys.
        """
        valid = [f.name for f in fields(cls)]
        values: dict[str, float] = {}
        for item in filter(None, (p.strip() for p in text.split(","))):
            key, sep, value = item.partition("=")
            key = key.strip()
            if not sep or key not in valid:
                raise InputError(f"noise: bad item {item!r} (expected KEY=VALUE with KEY one of {', '.join(valid)})")
            if key in values:
                raise InputError(f"noise: {key} is given twice")
            try:
                values[key] = float(value)
            except ValueError:
                raise InputError(f"noise: {key} needs a number, got {value!r}") from None
        return cls(**values)

    def to_text(self) -> str:
        """The :meth:`parse` form of the non-zero settings (``""`` for none)."""
        return ",".join(f"{f.name}={getattr(self, f.name)}" for f in fields(self) if getattr(self, f.name))


def check_noise(dataset: Dataset, noise: Noise) -> None:
    """Fail early when ``noise`` cannot be applied to ``dataset``.

    Raises:
        InputError: when erroneous demonstrations are asked for a dataset without a spec.
    """
    if _n_erroneous(dataset, noise) and dataset.spec is None:
        raise InputError(f"dataset {dataset.name}: noise errors=... needs the dataset's spec.json to generate erroneous demonstrations")


def _n_erroneous(dataset: Dataset, noise: Noise) -> int:
    return int(round(noise.errors * len(dataset.demonstrations)))


def apply_noise(dataset: Dataset, noise: Noise, seed: int = 0) -> tuple[Demonstration, ...]:
    """The dataset's demonstrations with ``noise`` applied (a new tuple; the dataset is unchanged).

    ``errors`` replaces ``round(errors * n)`` of the ``n`` demonstrations, chosen at random.

    Raises:
        InputError: when erroneous demonstrations are asked for a dataset without a spec.
    """
    check_noise(dataset, noise)
    rng = np.random.default_rng([seed, 7919])
    demos = list(dataset.demonstrations)
    n_err = _n_erroneous(dataset, noise)
    if n_err:
        for k in rng.choice(len(demos), n_err, replace=False):
            demos[k] = erroneous(dataset.spec, rng, demos[k].name)
    vocabulary = sorted({a for d in demos for a in d.actions})
    return tuple(_corrupt(d, noise, rng, vocabulary) for d in demos)


def _all(d: Demonstration) -> list[Segment]:
    return [s for t in d.tracks.values() for s in t]


def erroneous(spec: TaskSpec, rng: np.random.Generator, name: str) -> Demonstration:
    """A demonstration of ``spec`` that violates one of its constraints, drawn at random.

    The violated constraint is a subtask relation changed to another relation that can be realised with
    the rest, or a precedence reversed.

    Raises:
        InputError: when no constraint can be violated (a spec without constraints).
    """
    options: list[tuple[int, int]] = [(i, j) for i, s in enumerate(spec.subtasks) for j in range(len(s.constraints))]
    options += [(-1, j) for j in range(len(spec.precedence))]
    for k in rng.permutation(len(options)):
        for change in _changes(spec, *options[k], rng):
            try:  # the changed spec may not be realisable, or its demonstration not show the change
                wrong = replace(spec, **change)
                return demonstrate(wrong, random_variant(wrong, rng), rng, f"{name}_erroneous")
            except SpecError:
                continue
    raise InputError(f"spec {spec.name}: no constraint can be violated")


def _changes(spec: TaskSpec, i: int, j: int, rng: np.random.Generator) -> list[dict[str, Any]]:
    """:func:`dataclasses.replace` arguments that each change one constraint of ``spec``: precedence ``j``
    reversed (``i < 0``), or constraint ``j`` of subtask ``i`` set to every other relation, in random order."""
    if i < 0:
        a, b = spec.precedence[j]
        return [{"precedence": spec.precedence[:j] + ((b, a),) + spec.precedence[j + 1:]}]
    s = spec.subtasks[i]
    c = s.constraints[j]
    out = []
    for r in rng.permutation(len(RELATIONS)):
        if RELATIONS[r] is not c.relation:
            cs = s.constraints[:j] + (FixedRelation(c.source, RELATIONS[r], c.target),) + s.constraints[j + 1:]
            out.append({"subtasks": spec.subtasks[:i] + (replace(s, constraints=cs),) + spec.subtasks[i + 1:]})
    return out


def _corrupt(d: Demonstration, noise: Noise, rng: np.random.Generator, vocabulary: Sequence[str]) -> Demonstration:
    """``d`` with segments dropped, boundaries jittered (each track kept free of overlaps) and spurious
    segments of ``vocabulary`` added."""
    if not (noise.jitter or noise.drop or noise.spurious):
        return d
    tracks: dict[str, tuple[Segment, ...]] = {}
    for track, segs in d.tracks.items():
        kept = [s for s in segs if not (noise.drop and rng.random() < noise.drop)]
        out: list[Segment] = []
        for s in kept:
            start, end = s.start, s.end
            if noise.jitter:
                start, end = start + rng.normal(0, noise.jitter), end + rng.normal(0, noise.jitter)
            start = max(start, out[-1].end if out else -math.inf)
            end = max(end, start + 0.05)
            out.append(Segment(round(start, 3), round(end, 3), s.verb, s.object))
        tracks[track] = tuple(out)
    n_extra = rng.poisson(noise.spurious * len(_all(d))) if noise.spurious else 0
    names = list(tracks)
    lo_all = min((s.start for s in _all(d)), default=0.0)  # spurious segments stay within the demonstration
    hi_all = max((s.end for s in _all(d)), default=0.0)  # (no segments: no spurious ones either)
    for _ in range(n_extra):
        track = names[int(rng.integers(len(names)))]
        segs = tracks[track]
        length = float(rng.uniform(0.5, 2.0))
        bounds = [-math.inf] + [x for s in segs for x in (s.start, s.end)] + [math.inf]
        gaps = [(max(a, lo_all), min(b, hi_all)) for a, b in zip(bounds[::2], bounds[1::2])]
        gaps = [(a, b) for a, b in gaps if b - a > length + 0.2]
        if not gaps:
            continue
        a, b = gaps[int(rng.integers(len(gaps)))]
        start = float(rng.uniform(a + 0.1, b - length - 0.1))
        spurious = Action.parse(vocabulary[int(rng.integers(len(vocabulary)))])
        tracks[track] = tuple(sorted(segs + (Segment(round(start, 3), round(start + length, 3), spurious.verb, spurious.object),)))
    return Demonstration(d.name, tracks, d.weight)
