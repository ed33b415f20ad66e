"""The removed precedences of a structure: a view of action pairs that equals the tuple it stands for."""

import pickle

import numpy as np

from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.structure import ActionPairs, TaskStructure
from ttm.demonstration import Demonstration, Segment


def test_the_view_is_the_tuple_of_its_pairs():
    pairs = ActionPairs(("a x", "b y", "c z"), np.array([0, 0, 1]), np.array([1, 2, 2]))
    expected = (("a x", "b y"), ("a x", "c z"), ("b y", "c z"))
    assert len(pairs) == 3 and pairs._pairs is None  # counted without making the tuples
    assert pairs == expected and expected == pairs and pairs == list(expected) and pairs != expected[:2]
    assert tuple(pairs) == expected and pairs[1] == ("a x", "c z") and pairs[-1:] == expected[-1:]
    assert hash(pairs) == hash(expected) and repr(pairs) == repr(expected) and bool(pairs)
    assert not ActionPairs(("a",), np.zeros(0, np.int64), np.zeros(0, np.int64))
    assert pickle.loads(pickle.dumps(pairs)) == expected and type(pickle.loads(pickle.dumps(pairs))) is tuple


def test_inference_gives_the_removed_pairs_as_before():
    ab = Demonstration("ab", {"r": (Segment(0, 1, "pour", "milk"), Segment(2, 3, "pour", "cereals"))})
    ba = Demonstration("ba", {"r": (Segment(0, 1, "pour", "cereals"), Segment(2, 3, "pour", "milk"))})
    m = TemporalTaskModel()
    m.update([ab, ba])
    s = infer(m)
    assert s.removed_precedences == (("pour cereals", "pour milk"),)
    assert TaskStructure(s.subtasks, s.precedence, s.left_out, tuple(s.removed_precedences)) == s
