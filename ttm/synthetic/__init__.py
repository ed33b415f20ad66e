"""Synthetic demonstrations from a task specification (paper, Section V-A: "a generator ... takes as input a
set of actions, together with a set of temporal constraints between these actions, and outputs all possible
demonstrations, which are valid given the set of temporal constraints").

A :class:`TaskSpec` groups actions (verb, object, the hands that may do them, a duration) into subtasks,
relates actions of one subtask by any Allen relation, and orders subtasks by ``before``. A demonstration
performs the subtasks one after the other, in an order admitted by the precedence, with pauses between them;
within a subtask every action is placed so that each stated relation holds under the soft Allen relations of
:mod:`ttm.allen`.

Generation rules (what the paper leaves open):

- Actions chained by ``meets`` inside a subtask form an execution thread, done by one hand (the paper's
  threads: "sequences of actions, which were executed by one hand"). A hand assignment gives every thread
  one of the hands all its actions allow; it is admissible when every two threads of one hand are ordered
  by the constraints (so one hand never does two things at once).
- Relations are realised with a clearance: strict point relations ("before", "after") keep at least
  ``clearance`` seconds apart, "when" relations at most ``sync`` seconds apart (``meets`` leaves a gap of
  0..sync). With ``clearance`` above and ``sync`` below the margin, relate() recovers every stated relation.
- Timing is a simple temporal network per subtask (difference constraints between interval endpoints); it
  is checked by all-pairs shortest paths (a negative cycle means the relations cannot be realised) and
  sampled one endpoint at a time within the bounds the network still allows.
- Every valid demonstration: all admissible subtask orders x all admissible hand assignments x all
  combinations of discrete time choices (a duration or pause given as ``{"choices": [...]}``); continuous
  times (``[low, high]``) are sampled, seeded, for each of them.

The spec is JSON (``"format": "ttm-task-spec/1"``)::

    {"format": "ttm-task-spec/1", "name": "cleanup", "hands": ["left", "right"],
     "pause": [0.5, 2.0],
     "subtasks": [{"name": "soy_milk",
                   "actions": [{"verb": "lift", "object": "soy_milk", "hands": ["left", "right"],
                                "duration": [1, 3]}, ...],
                   "constraints": [{"from": "lift soy_milk", "relation": "meets", "to": "drop soy_milk"}]}],
     "precedence": [{"from": "soy_milk", "relation": "before", "to": "rusk"}]}

Modules: :mod:`~ttm.synthetic.spec` (the spec and its checks), :mod:`~ttm.synthetic.network` (threads and the
temporal network of a subtask), :mod:`~ttm.synthetic.orders` (subtask orders, hand assignments),
:mod:`~ttm.synthetic.generate` (variants, demonstrations, ground truth) and :mod:`~ttm.synthetic.dataset`
(dataset folders, read and written).
"""


from ttm.errors import SpecError
from ttm.synthetic.dataset import Dataset, load_dataset, load_truth, save_dataset
from ttm.synthetic.generate import (
    Variant,
    count_valid,
    demonstrate,
    ground_truth,
    random_variant,
    sample_demonstrations,
    valid_demonstrations,
    variants,
    violations,
)
from ttm.synthetic.orders import hand_assignments, orderings
from ttm.synthetic.spec import SPEC_FORMAT, SPEC_KEYS, ActionSpec, SubtaskSpec, TaskSpec, TimeSpec, load_spec

__all__ = [
    "SPEC_FORMAT",
    "SPEC_KEYS",
    "ActionSpec",
    "Dataset",
    "SpecError",
    "SubtaskSpec",
    "TaskSpec",
    "TimeSpec",
    "Variant",
    "count_valid",
    "demonstrate",
    "ground_truth",
    "hand_assignments",
    "load_dataset",
    "load_spec",
    "load_truth",
    "orderings",
    "random_variant",
    "sample_demonstrations",
    "save_dataset",
    "valid_demonstrations",
    "variants",
    "violations",
]
