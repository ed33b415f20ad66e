"""The model's memory follows the action pairs observed together; inference runs per component."""

import random

import numpy as np
import pytest

from benchmarks.bench_model import distinct, simultaneous
from tests.ttm.structure_cases import BIMACS, random_cases
from ttm import tally
from ttm.allen import Relation
from ttm.demonstration import Demonstration, Segment, load_demonstrations
from ttm.inference import explain, infer, infer_with_trace
from ttm.model import TemporalTaskModel


def model_of(demos):
    m = TemporalTaskModel()
    m.update(demos)
    return m


def tagged(demos, tag):
    """The same demonstrations on other objects (a task nobody showed with the others)."""
    return [
        Demonstration(d.name + tag, {h: tuple(Segment(s.start, s.end, s.verb, f"{s.object or ''}{tag}") for s in t)
                                     for h, t in d.tracks.items()}, d.weight)
        for d in demos
    ]


def test_memory_grows_with_the_pairs_observed_not_with_actions_squared():
    small, large = model_of(distinct(100, 10)), model_of(distinct(1_000, 10))
    assert len(large.actions) == 10 * len(small.actions) == 10_000
    # 10x the actions and 10x the observed pairs: about 10x the memory, not 100x
    assert large.nbytes < 12 * small.nbytes
    doc = large.to_dict()
    assert len(doc["edges"]) == 1_000 * 45  # one edge per pair shown together
    assert len(large.components()) == 1_000 and all(len(c.actions) == 10 for c in large.components())


def test_simultaneous_segments_all_relate_as_equals():
    m = model_of(simultaneous(60))
    assert len(m.components()) == 1
    assert m.frequencies("hold o3", "hold o40")[Relation.EQUALS] == 1.0
    assert sum(m.frequencies("hold o40", "hold o3").values()) == 1.0


@pytest.mark.parametrize("seed", range(3))
def test_counts_are_exact_in_any_order_and_any_batching(seed):
    rng = random.Random(seed)
    demos = [Demonstration(d.name, d.tracks, rng.choice([0.1, 1.0, 3.3, 1e6])) for d in distinct(40, 6)]
    demos += [d for _, ds in random_cases(3, seed) for d in ds]
    shuffled = demos[:]
    rng.shuffle(shuffled)
    one_by_one = TemporalTaskModel()
    for d in shuffled:
        one_by_one.add(d)
    assert model_of(demos) == one_by_one == TemporalTaskModel.from_dict(one_by_one.to_dict())
    a, b = model_of(demos).arrays(), one_by_one.arrays()
    ix = [b.actions.index(x) for x in a.actions]
    assert np.array_equal(a.frequencies, b.frequencies[np.ix_(ix, ix)])


def test_inference_per_component_equals_inference_over_the_whole_model():
    cases = [demos for _, demos in random_cases(12, seed=7)]
    for k in range(0, 12, 3):
        model = model_of(tagged(cases[k], "A") + tagged(cases[k + 1], "B") + tagged(cases[k + 2], "C"))
        assert len(model.components()) == 3
        per_component, whole = infer(model), infer(model.arrays())
        assert per_component == whole and per_component.removed_precedences == whole.removed_precedences


def test_components_are_snapshots_in_name_order():
    m = model_of(tagged(distinct(2, 4), "X"))
    first = m.components()
    assert [c.actions for c in first] == [tuple(sorted(c.actions)) for c in first]
    assert first[0].actions[0] < first[1].actions[0]
    with pytest.raises(ValueError):
        first[0].frequencies[0, 1, 0] = 5.0
    m.update(distinct(1, 4, seed=3))
    assert len(m.components()) == 3 and len(first) == 2


def test_explain_across_components_says_never_shown_together():
    m = model_of(tagged(distinct(3, 4), "X"))
    trace = infer_with_trace(m, support=0.0)[1]
    a, b = m.components()[0].actions[0], m.components()[1].actions[0]
    text = explain(trace, a, b)
    assert text.startswith(f"{a} -> {b}: never shown together") and "no order between them" in text


def test_a_batch_summed_over_its_actions_equals_every_pair_keyed(monkeypatch):
    # Real takes (recurring actions: hold bowl, lift cereals) at weights from 0 to 1e6, plus the muesli
    # demonstrations: few actions, so update() sums the batch over its actions' pairs first.
    demos = load_demonstrations(BIMACS) + load_demonstrations("tasks/muesli/demonstrations")
    weighted = [Demonstration(d.name, d.tracks, w) for d, w in zip(demos, [0, 0.1, 1, 3.3, 1e6] * len(demos))]
    summed = model_of(weighted)
    monkeypatch.setattr(tally, "_DENSE_MIN", 2**62)  # key every pair
    keyed = model_of(weighted)
    assert summed == keyed and summed.dumps() == keyed.dumps()
    assert [c.actions for c in summed.components()] == [c.actions for c in keyed.components()]
    one_by_one = TemporalTaskModel()
    for d in weighted:
        one_by_one.add(d)
    assert one_by_one.dumps() == summed.dumps()


def test_a_demonstration_at_weight_zero_links_no_components():
    m = model_of(tagged(distinct(1, 4), "X") + tagged(distinct(1, 4), "Y"))
    bridge = Demonstration("bridge", {"left": (Segment(0, 1, "use", "o0X"),), "right": (Segment(0, 1, "use", "o0Y"),)}, 0.0)
    m.update([bridge])
    assert len(m.components()) == 2 and len(TemporalTaskModel.from_dict(m.to_dict()).components()) == 2
