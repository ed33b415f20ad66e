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

Modules: :mod:`~ttm.evaluation.scoring` (constraints, precision and recall), :mod:`~ttm.evaluation.baselines`,
:mod:`~ttm.evaluation.noise` and :mod:`~ttm.evaluation.scenarios` (learning scenarios and :func:`evaluate`).
Dataset folders are read by :mod:`ttm.synthetic.dataset`.
"""

from ttm.evaluation.baselines import DROPPED, UNSEEN, Observations, naive_relations, version_space_update
from ttm.evaluation.noise import NOISE_LIMITS, NOISE_REASONS, Noise, apply_noise, check_noise, erroneous
from ttm.evaluation.scenarios import METHODS, Curve, Evaluation, ScenarioResult, evaluate, run_scenario, scenario_order
from ttm.evaluation.scoring import Constraint, Score, Truth, constraint, constraints, score
from ttm.synthetic.dataset import Dataset, load_dataset, load_truth

__all__ = [
    "DROPPED",
    "METHODS",
    "NOISE_LIMITS",
    "NOISE_REASONS",
    "Constraint",
    "Curve",
    "Dataset",
    "Evaluation",
    "Noise",
    "Observations",
    "Score",
    "ScenarioResult",
    "Truth",
    "UNSEEN",
    "apply_noise",
    "check_noise",
    "constraint",
    "constraints",
    "erroneous",
    "evaluate",
    "load_dataset",
    "load_truth",
    "naive_relations",
    "run_scenario",
    "scenario_order",
    "score",
    "version_space_update",
]
