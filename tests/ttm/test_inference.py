"""Inference reproduces the paper's outcomes: the clean-up task (V-C) and the muesli task (Table V)."""

import json

import networkx as nx
import pytest

from ttm.allen import Relation
from ttm.demonstration import Demonstration, Segment, load_demonstrations
from ttm.errors import InputError
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.structure import TaskStructure

CLEANUP = load_demonstrations("tasks/cleanup/demonstrations")
SYNTHETIC = [d for d in CLEANUP if d.name.startswith("synthetic")]
HUMAN = [d for d in CLEANUP if d.name.startswith("human")]


def model_of(demos, **kw):
    m = TemporalTaskModel(**kw)
    m.update(demos)
    return m


def by_name(structure, a, b):
    return (structure.subtask(a).id, structure.subtask(b).id)


def test_cleanup_synthetic_gives_three_unimanual_subtasks_in_a_chain():
    s = infer(model_of(SYNTHETIC))
    assert [(t.name, t.kind) for t in s.subtasks] == [("cereal_bars", "unimanual"), ("soy_milk", "unimanual"), ("rusk", "unimanual")]
    for t in s.subtasks:
        assert t.threads == ((f"lift {t.name}", f"drop {t.name}"),)
        assert t.relation(f"lift {t.name}", f"drop {t.name}") is Relation.MEETS
    assert set(s.precedence) == {by_name(s, "cereal_bars", "soy_milk"), by_name(s, "soy_milk", "rusk")}
    assert by_name(s, "cereal_bars", "rusk") in s.precedence_graph(closure=True).edges


def test_cleanup_with_the_weighted_human_demonstration_keeps_only_soy_milk_before_rusk():
    assert HUMAN[0].weight == 9
    m = model_of(SYNTHETIC)
    m.add(HUMAN[0])
    s = infer(m)
    assert len(s.subtasks) == 3
    assert s.precedence == (by_name(s, "soy_milk", "rusk"),)
    # the order most often demonstrated (9 of 10 demonstrations) still starts with the cereal bars
    assert [t.name for t in s.subtasks] == ["cereal_bars", "soy_milk", "rusk"]


def test_human_demonstration_at_weight_one_is_outvoted():
    m = model_of(SYNTHETIC)
    m.add(HUMAN[0], weight=1.0)
    s = infer(m)  # 1 of 10 reversed: human error, the chain stays
    assert len(s.precedence) == 2


def test_muesli_table_v():
    demos = load_demonstrations("tasks/muesli/demonstrations")
    assert len(demos) == 60
    s = infer(model_of(demos))
    assert len(s.subtasks) == 4 and all(t.kind == "bimanual" for t in s.subtasks)
    cut = s.subtask_of("cut banana")[0]
    pour_banana = s.subtask_of("pour cutting_board")[0]
    assert s.precedence == ((cut.id, pour_banana.id),)
    assert cut.relation("cut banana", "hold banana") is Relation.DURING
    # the recurring "hold bowl" was split off into each pouring subtask (step 4)
    assert len(s.subtask_of("hold bowl")) == 3
    for t in s.subtask_of("hold bowl"):
        pour = next(a for a in t.actions if a.startswith("pour"))
        assert t.relation(pour, "hold bowl") is Relation.DURING


def test_forbid_restores_an_order():
    m = model_of(SYNTHETIC)
    m.add(HUMAN[0])
    m.forbid("lift soy_milk", "before", "lift cereal_bars")
    m.forbid("drop soy_milk", "before", "lift cereal_bars")
    m.forbid("lift soy_milk", "before", "drop cereal_bars")
    m.forbid("drop soy_milk", "before", "drop cereal_bars")
    s = infer(m)
    assert by_name(s, "cereal_bars", "soy_milk") in s.precedence


def test_soft_equality_that_is_not_transitive_is_not_fixed_twice():
    # x ~ y and y ~ z are "equals" under the margin, x and z are "during": fixing all three contradicts.
    d = Demonstration("t", {"a": (Segment(1.0, 3.0, "x"),), "b": (Segment(0.8, 3.2, "y"),), "c": (Segment(0.6, 3.4, "z"),)})
    s = infer(model_of([d]))
    rels = {(r.source, r.relation, r.target) for t in s.subtasks for r in t.relations}
    assert ("x", Relation.EQUALS, "y") in rels and ("y", Relation.EQUALS, "z") in rels
    assert not any({r[0], r[2]} == {"x", "z"} for r in rels)


def test_rare_actions_are_left_out_and_reported():
    noisy = [Demonstration("oops", {"left": (Segment(0, 1, "wipe", "table"),)})]
    s = infer(model_of(SYNTHETIC * 2 + noisy))
    assert [a for a, _ in s.left_out] == ["wipe table"]
    assert "support threshold" in s.left_out[0][1]
    assert all("wipe table" not in t.actions for t in s.subtasks)


def test_structure_json_contract_and_round_trip():
    s = infer(model_of(SYNTHETIC))
    d = s.to_dict()
    assert d["format"] == "ttm-structure/1"
    first = d["subtasks"][0]
    assert set(first) >= {"id", "actions", "kind", "threads", "relations"}
    assert first["relations"] == [{"from": "lift cereal_bars", "relation": "meets", "to": "drop cereal_bars"}]
    assert d["subtask_relations"] == [{"from": "S1", "relation": "before", "to": "S2"}, {"from": "S2", "relation": "before", "to": "S3"}]
    assert len(s.to_dict(closure=True)["subtask_relations"]) == 3
    assert TaskStructure.from_dict(json.loads(json.dumps(s.to_dict(closure=True)))) == s


def test_precedence_is_a_reduced_dag():
    s = infer(model_of(SYNTHETIC))
    g = s.precedence_graph()
    assert nx.is_directed_acyclic_graph(g)
    assert set(nx.transitive_reduction(g).edges) == set(g.edges)


def test_bad_parameters():
    m = model_of(SYNTHETIC)
    with pytest.raises(InputError, match="unknown inference parameter"):
        infer(m, treshold=0.3)
    with pytest.raises(InputError, match="inference parameters: contradiction must be a number >= 0 and <= 1, got 2"):
        infer(m, contradiction=2)


def test_empty_model():
    assert infer(TemporalTaskModel()).subtasks == ()


def test_split_along_a_shared_hold_recurses_into_each_part():
    # "hold h" is concurrent with three threads; two of them (a, b) are also concurrent with each other.
    d = Demonstration("t", {
        "left": (Segment(0.0, 10.0, "hold", "h"),),
        "right": (Segment(1.0, 3.0, "use", "a"), Segment(5.0, 7.0, "use", "c")),
        "third": (Segment(1.05, 3.02, "grip", "b"),),
    })
    s = infer(model_of([d]))
    parts = sorted((sorted(t.actions), t.kind) for t in s.subtasks)
    assert parts == [(["grip b", "hold h", "use a"], "multimanual"), (["hold h", "use c"], "bimanual")]


@pytest.mark.parametrize("doc, message", [
    ([], "not a ttm-structure/1"),
    ({"format": "ttm-structure/1", "subtasks": [{"id": "S1"}]}, "subtask 0: missing key 'actions'"),
    ({"format": "ttm-structure/1", "subtasks": [], "subtask_relations": [{"from": "S1", "to": "S2"}]}, "unknown subtasks: S1, S2"),
])
def test_bad_structure_documents(doc, message):
    with pytest.raises(InputError, match=message):
        TaskStructure.from_dict(doc)


def test_cyclic_structure_document():
    d = infer(model_of(SYNTHETIC)).to_dict()
    d["subtask_relations"].append({"from": "S3", "relation": "before", "to": "S1"})
    with pytest.raises(InputError, match="cycle"):
        TaskStructure.from_dict(d)


def test_cyclic_evidence_gives_an_acyclic_order():
    # Each pair was only ever demonstrated on its own: a before b, b before c, and (twice) c before a.
    def pair(name, x, y):
        return Demonstration(name, {"right": (Segment(0, 1, "take", x), Segment(2, 3, "take", y))})
    demos = [pair("ab", "a", "b"), pair("bc", "b", "c"), pair("ca1", "c", "a"), pair("ca2", "c", "a")]
    s = infer(model_of(demos), support=0)
    g = s.precedence_graph(names=True)
    assert nx.is_directed_acyclic_graph(g)
    assert ("c", "a") in g.edges  # the most demonstrated edge is kept
    assert len(nx.transitive_closure_dag(g).edges) == 3
