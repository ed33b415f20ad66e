"""Learning-curve evaluation against ground truth (paper, Section V-A, Fig. 3 and 4), with baselines.

A *constraint* is an unordered pair of actions with its relation, written ``(a, relation, b)`` with
``a < b`` and the relation of a to b. The constraints of a :class:`~ttm.structure.TaskStructure` are its
fixed intra-subtask relations plus ``before`` between every action pair of two ordered subtasks (the
transitive closure), leaving out actions several subtasks share: their pooled relations order nothing.
Against the ground truth (a structure too): TP same pair and relation, FP inferred but not in the ground
truth, FN in the ground truth but not inferred; precision is 0 when nothing is inferred, recall 1 when the
ground truth has no constraints.

A *learning scenario* starts from one random demonstration and adds unseen ones one at a time until all
are in, inferring after each addition; scenario ``k`` of seed ``s`` draws its order from
``numpy.random.default_rng([s, k])``. Every method sees the same scenarios:

- ``ttm``: :class:`~ttm.model.TemporalTaskModel` + :func:`ttm.inference.infer` (the paper);
- ``version_space``: the precedence-graph learner of Ekvall and Kragic and Pardowitz et al., extended to
  all 13 relations so it can be scored on the same constraints: a pair keeps the relation of the first
  demonstration that shows it until a demonstration shows anything else (another relation, or several
  between recurring actions); then the pair is dropped for good;
- ``naive``: every pair observed gets its most frequent relation in the model (ties: the first relation).

A scenario is *correct* (Fig. 4) when its constraints between actions that share no ground-truth subtask
(the inter-subtask relations) are exactly the ground truth's.

:class:`Noise` corrupts the demonstrations once, before the scenarios, so all methods see the same data:
jittered boundaries, dropped and spurious segments, and a fraction of erroneous demonstrations that
violate one true constraint (generated from the dataset's spec with that constraint changed).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, Sequence

import numpy as np

from ttm.allen import DEFAULT_MARGIN, RELATIONS, Relation
from ttm.demonstration import Demonstration, Segment, split_action
from ttm.errors import InputError
from ttm.files import at, number
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.parallel import Executor, LocalExecutor
from ttm.structure import FixedRelation, TaskStructure
from ttm.synthetic import Dataset, SpecError, TaskSpec, demonstrate, load_dataset, load_truth, random_variant

METHODS = ("ttm", "version_space", "naive")
Constraint = tuple[str, Relation, str]

# --------------------------------------------------------------------------------------------------
# Constraints and scores
# --------------------------------------------------------------------------------------------------


def constraint(a: str, relation: Relation, b: str) -> Constraint:
    """The normalised constraint ``a relation b``: the smaller name first."""
    return (a, relation, b) if a <= b else (b, relation.inverse, a)


def constraints(structure: TaskStructure) -> frozenset[Constraint]:
    """Fixed intra-subtask relations plus ``before`` between the unshared actions of ordered subtasks."""
    out = {constraint(r.source, r.relation, r.target) for s in structure.subtasks for r in s.relations}
    count = Counter(a for s in structure.subtasks for a in s.actions)
    by_id = {s.id: s for s in structure.subtasks}
    for x, y in structure.precedence_graph(closure=True).edges:
        for a in by_id[x].actions:
            for b in by_id[y].actions:
                if count[a] == 1 and count[b] == 1:
                    out.add(constraint(a, Relation.BEFORE, b))
    return frozenset(out)


@dataclass(frozen=True)
class Score:
    """Precision and recall of one set of constraints, and whether its inter-subtask part is exact."""

    precision: float
    recall: float
    correct: bool


@dataclass(frozen=True)
class Truth:
    """Ground truth prepared for scoring: its constraints, and which action pairs share a subtask."""

    constraints: frozenset[Constraint]
    same_subtask: frozenset[tuple[str, str]]

    @classmethod
    def of(cls, structure: TaskStructure) -> "Truth":
        pairs = {tuple(sorted((a, b))) for s in structure.subtasks for a in s.actions for b in s.actions if a != b}
        return cls(constraints(structure), frozenset(pairs))

    def inter(self, cs: frozenset[Constraint]) -> frozenset[Constraint]:
        """The constraints between actions that share no ground-truth subtask."""
        return frozenset(c for c in cs if (c[0], c[2]) not in self.same_subtask)


def score(inferred: frozenset[Constraint], truth: Truth) -> Score:
    """TP, FP, FN exactly as the module describes; precision 0 for an empty inference, recall 1 for a ground
    truth without constraints."""
    tp = len(inferred & truth.constraints)
    precision = tp / len(inferred) if inferred else 0.0
    recall = tp / len(truth.constraints) if truth.constraints else 1.0
    return Score(precision, recall, truth.inter(inferred) == truth.inter(truth.constraints))


# --------------------------------------------------------------------------------------------------
# Baselines, over per-demonstration relation arrays in one action vocabulary
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Observations:
    """What each demonstration shows, over the actions of all of them.

    Attributes:
        actions: the vocabulary, sorted.
        counts: (demos, n, n, 13) weighted relation frequencies of each demonstration on its own (the
            model's counting: a one-demonstration :class:`TemporalTaskModel`).
    """

    actions: tuple[str, ...]
    counts: np.ndarray

    @classmethod
    def of(cls, demos: Sequence[Demonstration], margin: float = DEFAULT_MARGIN) -> "Observations":
        actions = tuple(sorted({a for d in demos for a in d.actions}))
        index = {a: i for i, a in enumerate(actions)}
        counts = np.zeros((len(demos), len(actions), len(actions), len(RELATIONS)))
        for k, d in enumerate(demos):
            m = TemporalTaskModel(margin)
            m.add(d)
            arr = m.arrays()
            ix = [index[a] for a in arr.actions]
            counts[k][np.ix_(ix, ix)] = arr.frequencies
        return cls(actions, counts)

    def to_constraints(self, relation_of: np.ndarray) -> frozenset[Constraint]:
        """Constraints from an (n, n) array of relation indices of i to j (negative: none), upper triangle."""
        i, j = np.nonzero(np.triu(relation_of >= 0, 1))
        return frozenset((self.actions[a], RELATIONS[relation_of[a, b]], self.actions[b]) for a, b in zip(i, j))


UNSEEN, DROPPED = -1, -2


def version_space_update(state: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """One demonstration's update of the version space (an (n, n) array: relation index, UNSEEN or DROPPED).

    Args:
        state: the hypotheses so far.
        counts: (n, n, 13) relation frequencies of the new demonstration alone.
    """
    shown = (counts > 0).sum(axis=2)
    seen_now = np.where(shown == 1, np.argmax(counts, axis=2), np.where(shown > 1, DROPPED, UNSEEN))
    return np.where(state == UNSEEN, seen_now, np.where((seen_now == UNSEEN) | (seen_now == state), state, DROPPED))


def naive_relations(counts: np.ndarray) -> np.ndarray:
    """The most frequent relation of every observed pair ((n, n) relation indices, -1 unobserved)."""
    return np.where(counts.sum(axis=2) > 0, np.argmax(counts, axis=2), -1)


# --------------------------------------------------------------------------------------------------
# Noise
# --------------------------------------------------------------------------------------------------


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
        verb, obj = split_action(vocabulary[int(rng.integers(len(vocabulary)))])
        tracks[track] = tuple(sorted(segs + (Segment(round(start, 3), round(start + length, 3), verb, obj),)))
    return Demonstration(d.name, tracks, d.weight)


# --------------------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScenarioResult:
    """The scores after each added demonstration: arrays of shape (methods, n_demos), rows in METHODS order."""

    precision: np.ndarray
    recall: np.ndarray
    correct: np.ndarray


def scenario_order(n: int, seed: int, k: int) -> np.ndarray:
    """The order in which scenario ``k`` of ``seed`` adds the ``n`` demonstrations."""
    return np.random.default_rng([seed, k]).permutation(n)


def run_scenario(
    demos: Sequence[Demonstration], obs: Observations, truth: Truth, order: Sequence[int],
    margin: float = DEFAULT_MARGIN, params: dict[str, float] | None = None,
) -> ScenarioResult:
    """Add ``demos`` in ``order`` one at a time; after each, score every method (rows in METHODS order)."""
    params = params or {}
    n = len(order)
    out = np.zeros((3, len(METHODS), n))  # (measure: precision, recall, correct; method; step)
    model = TemporalTaskModel(margin)
    space = np.full(obs.counts.shape[1:3], UNSEEN)
    counts = np.zeros(obs.counts.shape[1:])
    for step, k in enumerate(order):
        model.add(demos[k])
        space = version_space_update(space, obs.counts[k])
        counts += obs.counts[k]
        results = (
            constraints(infer(model, **params)),
            obs.to_constraints(space),
            obs.to_constraints(naive_relations(counts)),
        )
        for m, inferred in enumerate(results):
            s = score(inferred, truth)
            out[:, m, step] = (s.precision, s.recall, s.correct)
    return ScenarioResult(out[0], out[1], out[2].astype(bool))


@dataclass(frozen=True)
class Curve:
    """One method's learning curves, indexed by number of demonstrations minus one."""

    n_demos: list[int]
    precision_mean: list[float]
    precision_std: list[float]
    recall_mean: list[float]
    recall_std: list[float]
    correct_fraction: list[float]

    def to_dict(self) -> dict[str, list]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Evaluation:
    """The result of :func:`evaluate`; :meth:`to_dict` is the ``ttm eval --json`` document."""

    dataset: str
    scenarios: int
    methods: dict[str, Curve]
    seed: int = 0
    noise: Noise = field(default_factory=Noise)

    def to_dict(self) -> dict[str, Any]:
        return {"dataset": self.dataset, "scenarios": self.scenarios,
                "methods": {m: c.to_dict() for m, c in self.methods.items()}}

    def at(self, method: str, n_demos: int) -> dict[str, float]:
        """The measures of ``method`` after ``n_demos`` demonstrations (more than there are: the last).

        Raises:
            ValueError: for ``n_demos`` < 1.
        """
        if n_demos < 1:
            raise ValueError(f"n_demos counts from 1, got {n_demos}")
        c = self.methods[method]
        i = min(n_demos, len(c.n_demos)) - 1
        return {f.name: getattr(c, f.name)[i] for f in fields(c)}


def _aggregate(results: Sequence[ScenarioResult]) -> dict[str, Curve]:
    p = np.stack([r.precision for r in results])
    r_ = np.stack([r.recall for r in results])
    c = np.stack([r.correct for r in results])
    n = p.shape[2]
    return {
        m: Curve(list(range(1, n + 1)), p[:, k].mean(0).tolist(), p[:, k].std(0).tolist(),
                 r_[:, k].mean(0).tolist(), r_[:, k].std(0).tolist(), c[:, k].mean(0).tolist())
        for k, m in enumerate(METHODS)
    }


def _scenario(shared: tuple, order: np.ndarray) -> ScenarioResult:
    demos, obs, truth, margin, params = shared  # prepared once, sent to each worker once
    return run_scenario(demos, obs, truth, order, margin, params)


def evaluate(
    dataset: Dataset,
    scenarios: int = 100,
    seed: int = 0,
    noise: Noise = Noise(),
    margin: float = DEFAULT_MARGIN,
    params: dict[str, float] | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    executor: Executor | None = None,
) -> Evaluation:
    """Run ``scenarios`` learning scenarios over the (noisy) dataset for every method.

    Args:
        dataset: demonstrations and ground truth.
        scenarios: how many; each adds all demonstrations in its own seeded random order.
        seed: seeds the scenario orders and the noise.
        noise: applied once to the demonstrations before the scenarios.
        margin: the soft Allen margin of the models.
        params: inference parameters for :func:`ttm.inference.infer`.
        workers: processes (default: the machine's cores, at most the scenario count); 1 runs in-process.
        progress: called with (scenarios done, scenarios) as they finish.
        executor: runs the scenarios (default: a :class:`~ttm.parallel.LocalExecutor` of ``workers``); the
            result does not depend on it.

    Raises:
        InputError: for fewer than one scenario, a negative seed or an unusable noise setting.
    """
    if scenarios < 1:
        raise InputError(f"need at least one scenario, got {scenarios}")
    if seed < 0:
        raise InputError(f"the seed must be >= 0, got {seed}")
    demos = apply_noise(dataset, noise, seed) if noise.any else dataset.demonstrations
    obs = Observations.of(demos, margin)
    truth = Truth.of(dataset.truth)
    orders = [scenario_order(len(demos), seed, k) for k in range(scenarios)]
    results: list[ScenarioResult | None] = [None] * scenarios
    runner = executor or LocalExecutor(workers)
    for k, out in enumerate(runner.map(_scenario, (demos, obs, truth, margin, params), orders)):
        if out.error:
            raise RuntimeError(f"scenario {out.index} of {dataset.name} was lost: {out.error}")
        results[out.index] = out.value
        if progress:
            progress(k + 1, scenarios)
    return Evaluation(dataset.name, scenarios, _aggregate(results), seed, noise)
