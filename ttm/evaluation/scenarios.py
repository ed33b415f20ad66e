"""Learning scenarios, their learning curves per method, and :func:`evaluate`, which runs them on an executor."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Callable, Sequence

import numpy as np

from ttm.allen import DEFAULT_MARGIN
from ttm.demonstration import Demonstration
from ttm.errors import InputError
from ttm.evaluation.baselines import UNSEEN, Observations, naive_relations, version_space_update
from ttm.evaluation.noise import Noise, apply_noise
from ttm.evaluation.scoring import Truth, constraints, score
from ttm.files import at
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.parallel import Executor, LocalExecutor
from ttm.synthetic import Dataset


METHODS = ("ttm", "version_space", "naive")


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
