"""Whatever the demonstrations, inference returns a well-formed structure (hypothesis over random data)."""

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from ttm.allen import Relation
from ttm.demonstration import Demonstration, Segment
from ttm.inference import infer
from ttm.model import TemporalTaskModel

VERBS = ["lift", "hold", "pour", "place", "cut"]
OBJECTS = ["bowl", "milk", "knife", None]


@st.composite
def demonstrations(draw):
    demos = []
    for k in range(draw(st.integers(1, 8))):
        tracks = {}
        for hand in draw(st.sampled_from([("left", "right"), ("left", "right", "third"), ("right",)])):
            t, segs = 0.0, []
            for _ in range(draw(st.integers(0, 7))):
                t += draw(st.sampled_from([0.0, 0.05, 0.2, 0.5, 1.5]))
                d = draw(st.sampled_from([0.1, 0.3, 1.0, 2.0, 4.0]))
                segs.append(Segment(t, t + d, draw(st.sampled_from(VERBS)), draw(st.sampled_from(OBJECTS))))
                t += d
            tracks[hand] = tuple(segs)
        demos.append(Demonstration(f"d{k}", tracks, draw(st.sampled_from([1.0, 0.5, 3.0]))))
    return demos


@given(demonstrations(), st.sampled_from([0.0, 0.1, 0.3]))
@settings(max_examples=150, deadline=None)
def test_structure_is_well_formed(demos, support):
    model = TemporalTaskModel()
    model.update(demos)
    s = infer(model, support=support)
    left_out = {a for a, _ in s.left_out}
    covered = {a for t in s.subtasks for a in t.actions}
    assert covered | left_out == set(model.actions) and not covered & left_out
    assert len({t.id for t in s.subtasks}) == len(s.subtasks) == len({t.name for t in s.subtasks})
    for t in s.subtasks:
        in_threads = [a for thread in t.threads for a in thread]
        assert sorted(in_threads) == sorted(t.actions)
        assert t.kind == {1: "unimanual", 2: "bimanual"}.get(len(t.threads), "multimanual")
        for thread in t.threads:
            for a, b in zip(thread, thread[1:]):
                assert t.relation(a, b) is Relation.MEETS
        for r in t.relations:
            assert r.relation.is_basic and {r.source, r.target} <= set(t.actions)
            assert model.frequencies(r.source, r.target)[r.relation] > 0  # only what was observed
    g = s.precedence_graph()
    assert nx.is_directed_acyclic_graph(g)
    assert set(nx.transitive_reduction(g).edges) == set(g.edges)
    ids = [t.id for t in s.subtasks]
    assert all(ids.index(a) < ids.index(b) for a, b in g.edges)  # numbered in an order that respects it
