"""Each inference step on its own, on hand-made models that isolate it (paper, Fig. 2)."""

import dataclasses

import numpy as np
import pytest

from tests.ttm.structure_cases import datasets
from ttm.allen import INVERSE_INDEX, Relation
from ttm.demonstration import Demonstration, Segment
from ttm.dot import steps_dot
from ttm.errors import InputError
from ttm.inference import (
    InferenceParams,
    InferenceTrace,
    execution_threads,
    explain,
    fix_concurrency,
    infer,
    infer_with_trace,
    order_subtasks,
    remove_contradictions,
    split_subtasks,
)
from ttm.model import ModelArrays, TemporalTaskModel
from ttm.text import steps_text

P = InferenceParams()
B, A = Relation.BEFORE, Relation.AFTER


def arrays(actions, observed, weight):
    """A model snapshot by hand: ``observed[(a, b)] = {relation: weight}``; every pair shown in all demos."""
    n = len(actions)
    freq = np.zeros((n, n, 13))
    for (a, b), rels in observed.items():
        i, j = actions.index(a), actions.index(b)
        for r, w in rels.items():
            freq[i, j, r.index] += w
            freq[j, i, INVERSE_INDEX[r.index]] += w
    together = np.full((n, n), float(weight))
    first = np.zeros((n, n), dtype=np.int64)
    return ModelArrays(tuple(actions), freq, together, first, float(weight))


def seg(t0, t1, action):
    verb, _, obj = action.partition(" ")
    return Segment(t0, t1, verb, obj or None)


def demo(name, **tracks):
    return Demonstration(name, {h: tuple(seg(*s) for s in segs) for h, segs in tracks.items()})


# ------------------------------------------------------------------------------------------------ step 1


@pytest.mark.parametrize("reversed_, removed", [(11, True), (10, False), (12, True)])
def test_a_contradiction_at_exactly_the_threshold_is_removed(reversed_, removed):
    pre = remove_contradictions(arrays(["a x", "b y"], {("a x", "b y"): {B: 100 - reversed_, A: reversed_}}, 100), P)
    assert pre.actions == ("a x", "b y")
    assert bool(pre.mostly[0, 1]) and bool(pre.removed[0, 1]) is removed and bool(pre.removed[1, 0]) is removed
    assert pre.removed_pairs() == ((("a x", "b y"),) if removed else ())


def test_a_predominantly_concurrent_pair_is_not_a_contradictory_precedence():
    pre = remove_contradictions(arrays(["h x", "p y"], {("h x", "p y"): {Relation.CONTAINS: 60, B: 20, A: 20}}, 60), P)
    assert not pre.mostly[0, 1] and not pre.removed[0, 1]
    assert pre.concurrent[0, 1] == Relation.CONTAINS.index and pre.concurrent_share[0, 1] == 1.0


def test_step_results_are_frozen():
    pre = remove_contradictions(arrays(["a x", "b y"], {("a x", "b y"): {B: 5}}, 5), P)
    with pytest.raises(ValueError):
        pre.removed[0, 1] = True
    with pytest.raises(dataclasses.FrozenInstanceError):
        pre.actions = ()
    threads = execution_threads(pre, P)
    with pytest.raises(TypeError):
        threads.successor[0] = 1


# ------------------------------------------------------------------------------------------------ step 2


def test_a_meets_chain_on_one_object_across_two_hands_is_one_thread():
    """The left hand lifts the cup and hands it over; the right pours and places it: one thread."""
    demos = [
        demo(f"d{k}", left=[(0, 1, "lift cup")], right=[(1.0 + 0.01 * k, 3, "pour cup"), (3, 4, "place cup"),
                                                        (5, 6, "wipe table")])
        for k in range(5)
    ]
    model = TemporalTaskModel()
    model.update(demos)
    pre = remove_contradictions(model.arrays(), P)
    threads = execution_threads(pre, P)
    heads = [i for i in range(len(pre.actions)) if i not in threads.predecessor]
    chains = {tuple(pre.actions[i] for i in threads.thread(h)) for h in heads}
    # wipe table follows place cup by a gap and handles another object: not chained
    assert chains == {("lift cup", "pour cup", "place cup"), ("wipe table",)}
    assert {r if r.is_basic else r.inverse for r in threads.network.fixed.values()} == {Relation.MEETS}


def test_meets_between_different_objects_do_not_chain():
    pre = remove_contradictions(arrays(["lift a", "lift b"], {("lift a", "lift b"): {Relation.MEETS: 10}}, 10), P)
    assert dict(execution_threads(pre, P).successor) == {}


# ------------------------------------------------------------------------------------------------ step 3


def test_concurrency_that_contradicts_an_earlier_fix_is_discarded():
    """x equals y and y equals z are fixed first; x during z (weaker group) then contradicts them."""
    names = ["a x", "b y", "c z"]
    pre = remove_contradictions(arrays(names, {
        ("a x", "b y"): {Relation.EQUALS: 10},
        ("b y", "c z"): {Relation.EQUALS: 9, Relation.DURING: 1},
        ("a x", "c z"): {Relation.DURING: 8, Relation.EQUALS: 2},
    }, 10), P)
    fixed = fix_concurrency(pre, execution_threads(pre, P), P)
    assert fixed.network.fixed == {(0, 1): Relation.EQUALS, (1, 2): Relation.EQUALS}
    assert fixed.discarded == ((0, Relation.DURING, 2),)
    text = explain(infer_with_trace(arrays(names, {
        ("a x", "b y"): {Relation.EQUALS: 10},
        ("b y", "c z"): {Relation.EQUALS: 9, Relation.DURING: 1},
        ("a x", "c z"): {Relation.DURING: 8, Relation.EQUALS: 2},
    }, 10))[1], "a x", "c z")
    assert "step 3: a x during c z was predominant but contradicted relations fixed before" in text


def test_step_3_starts_from_step_2_and_does_not_change_it():
    pre = remove_contradictions(arrays(["lift c", "pour c", "hold b"], {
        ("lift c", "pour c"): {Relation.MEETS: 10}, ("hold b", "pour c"): {Relation.CONTAINS: 10},
        ("hold b", "lift c"): {Relation.OVERLAPS: 10},
    }, 10), P)
    threads = execution_threads(pre, P)
    before = dict(threads.network.fixed)
    fixed = fix_concurrency(pre, threads, P)
    assert dict(threads.network.fixed) == before and set(before) < set(fixed.network.fixed)


# ------------------------------------------------------------------------------------------------ step 4


def _hold_with_pours(k):
    """One hold (the hub) during k pour threads that do not relate to each other."""
    demos = []
    for d in range(6):
        right, t = [], 1.0
        for p in range(k):
            right += [(t, t + 1, f"lift p{p}"), (t + 1, t + 2, f"pour p{p}"), (t + 2, t + 3, f"place p{p}")]
            t += 4.5
        demos.append(demo(f"d{d}", left=[(0.0, t + 0.5, "hold bowl")], right=right))
    model = TemporalTaskModel()
    model.update(demos)
    return model


def test_a_four_thread_component_is_split_along_its_hub():
    (trace,) = infer_with_trace(_hold_with_pours(3))[1].components
    net = trace.fixed.network
    assert len(set(net.component)) == 1  # one component of fixed relations: hold + three pour threads
    subtasks = split_subtasks(trace.precedences, trace.threads, trace.fixed)
    names = trace.precedences.actions
    got = sorted(sorted(names[i] for i in m) for m in subtasks.members)
    assert got == [sorted(["hold bowl", f"lift p{p}", f"pour p{p}", f"place p{p}"]) for p in range(3)]
    assert all(len(t) == 2 for t in subtasks.threads)


# ------------------------------------------------------------------------------------------------ step 5


def test_subtasks_with_mixed_precedences():
    """a before b in every demonstration; c before d in half of them only; every pair across a and b agrees."""
    demos = []
    for k in range(8):
        cd = [(10, 11, "lift c"), (11, 12, "drop c"), (13, 14, "lift d"), (14, 15, "drop d")]
        if k % 2:
            cd = [(10, 11, "lift d"), (11, 12, "drop d"), (13, 14, "lift c"), (14, 15, "drop c")]
        demos.append(demo(f"d{k}", right=[(0, 1, "lift a"), (1, 2, "drop a"), (3, 4, "lift b"), (4, 5, "drop b"), *cd]))
    model = TemporalTaskModel()
    model.update(demos)
    (trace,) = infer_with_trace(model)[1].components
    order = order_subtasks(trace.precedences, trace.subtasks, P)
    names = trace.precedences.actions
    label = [min(names[i] for i in m).split()[1] for m in trace.subtasks.members]
    before = {(label[a], label[b]) for a, b in zip(*np.nonzero(order.before))}
    assert ("a", "b") in before and ("c", "d") not in before and ("d", "c") not in before
    assert {("a", "c"), ("a", "d"), ("b", "c"), ("b", "d")} <= before
    assert ("a", "c") not in {(label[a], label[b]) for a, b in zip(*np.nonzero(order.reduced))}


# ------------------------------------------------------------------------------------------------ chaining


@pytest.mark.parametrize("name", ["cleanup", "muesli", "motor_disassembly"])
def test_infer_chains_the_steps_and_the_trace_holds_them(name):
    demos = dict(datasets())[name]
    model = TemporalTaskModel()
    model.update(demos)
    structure, trace = infer_with_trace(model)
    assert isinstance(trace, InferenceTrace) and trace.structure == structure == infer(model)
    (part,) = trace.components  # every demonstration shows every subtask: one component
    pre = remove_contradictions(model.arrays(), P)
    threads = execution_threads(pre, P)
    fixed = fix_concurrency(pre, threads, P)
    assert fixed == part.fixed and split_subtasks(pre, threads, fixed) == part.subtasks
    assert infer(model, InferenceParams(support=0.3)) == infer(model, support=0.3)
    text = steps_text(trace)
    assert [line.split(",")[0] for line in text.splitlines() if line.startswith("step")] == [f"step {k}" for k in range(1, 6)]
    assert all(f"{s.id} {s.name} ({s.kind})" in text for s in structure.subtasks)
    dot = steps_dot(trace)
    assert all(f"subgraph cluster_s{k}" in dot for k in range(1, 6)) and dot.count("{") == dot.count("}")


def test_explain_names_the_forbid_rules_that_decided_a_pair():
    demos = [demo(f"d{k}", right=[(0, 1, "pour milk"), (2, 3, "pour cereals")] if k % 2 else
                  [(0, 1, "pour cereals"), (2, 3, "pour milk")]) for k in range(10)]
    model = TemporalTaskModel()
    model.update(demos)
    assert "forbidden" not in explain(model, "pour milk", "pour cereals")
    model.forbid("pour milk", "before", "pour cereals")
    trace = infer_with_trace(model)[1]
    text = explain(trace, "pour cereals", "pour milk")
    assert "forbidden: pour milk before pour cereals" in text
    assert text.splitlines()[-1] == "  step 5: subtasks S1 cereals and S2 milk: S1 before S2"
    with pytest.raises(InputError, match="parameters belong to the inference run"):
        explain(trace, "pour milk", "pour cereals", support=0.5)
    with pytest.raises(InputError, match="unknown action 'pour juice'"):
        explain(trace, "pour juice", "pour milk")
