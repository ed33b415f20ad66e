"""The temporal task model: weighted counts, the contrary edge, forbid, order independence, files."""

import json
import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttm.allen import Relation
from ttm.demonstration import Demonstration, Segment
from ttm.model import ModelError, TemporalTaskModel


def demo(name, weight=1.0, **tracks):
    return Demonstration(name, {t: tuple(Segment(*s) for s in segs) for t, segs in tracks.items()}, weight)


CEREALS_FIRST = demo("a", right=[(0, 2, "pour", "cereals"), (3, 5, "pour", "milk")])
MILK_FIRST = demo("b", right=[(0, 2, "pour", "milk"), (3, 5, "pour", "cereals")])


def test_counts_as_in_the_paper_example():
    # Section IV-C: 7 times cereals before milk, 3 times the other way round.
    m = TemporalTaskModel()
    for _ in range(7):
        m.add(CEREALS_FIRST)
    for _ in range(3):
        m.add(MILK_FIRST)
    f = m.frequencies("pour cereals", "pour milk")
    assert f[Relation.BEFORE] == 7 and f[Relation.AFTER] == 3
    assert sum(f.values()) == 10
    g = m.frequencies("pour milk", "pour cereals")
    assert g[Relation.BEFORE] == 3 and g[Relation.AFTER] == 7


def test_hands_are_abstracted_and_weights_count():
    m = TemporalTaskModel()
    m.add(demo("l", left=[(0, 4, "hold", "bowl")], right=[(1, 3, "pour", "milk")]), weight=2.5)
    m.add(demo("r", weight=0.5, right=[(0, 4, "hold", "bowl")], left=[(1, 3, "pour", "milk")]))
    assert m.frequencies("hold bowl", "pour milk")[Relation.CONTAINS] == 3.0
    assert m.frequencies("pour milk", "hold bowl")[Relation.DURING] == 3.0
    assert m.support("pour milk") == 3.0 and m.total_weight == 3.0 and m.n_demonstrations == 2


def test_repeated_occurrences_count_every_pair():
    m = TemporalTaskModel()
    m.add(demo("x", left=[(0, 1, "hold", "bowl"), (5, 6, "hold", "bowl")], right=[(2, 3, "pour", "milk")]))
    f = m.frequencies("hold bowl", "pour milk")
    assert f[Relation.BEFORE] == 1 and f[Relation.AFTER] == 1
    assert m.support("hold bowl") == 1  # one demonstration shows it


def test_forbid_keeps_the_frequency_at_zero_for_good():
    m = TemporalTaskModel()
    m.forbid("pour milk", "before", "pour cereals")  # before either action was ever seen
    m.add(MILK_FIRST)
    m.add(CEREALS_FIRST)
    assert m.frequencies("pour milk", "pour cereals")[Relation.BEFORE] == 0
    assert m.frequencies("pour cereals", "pour milk")[Relation.AFTER] == 0
    assert m.frequencies("pour cereals", "pour milk")[Relation.BEFORE] == 1
    m.add(MILK_FIRST, weight=10)
    assert m.frequencies("pour milk", "pour cereals")[Relation.BEFORE] == 0


def test_bad_weights_and_relations():
    m = TemporalTaskModel()
    with pytest.raises(ModelError, match="weight"):
        m.add(CEREALS_FIRST, weight=-1)
    with pytest.raises(ModelError, match="unknown Allen relation 'sometimes'"):
        m.forbid("a", "sometimes", "b")
    with pytest.raises(ModelError, match="unknown action 'nope'"):
        m.frequencies("nope", "pour milk")
    assert m.n_demonstrations == 0


segment_lists = st.lists(
    st.tuples(st.integers(0, 30), st.integers(1, 8), st.sampled_from(["lift", "pour", "hold"]), st.sampled_from(["a", "b", None])),
    min_size=1, max_size=6,
)


@st.composite
def demos(draw):
    out = []
    for k in range(draw(st.integers(1, 6))):
        tracks = {}
        for hand in ("left", "right"):
            t, segs = 0.0, []
            for gap, dur, verb, obj in draw(segment_lists):
                start = t + gap * 0.1
                segs.append(Segment(start, start + dur * 0.25, verb, obj))
                t = start + dur * 0.25
            tracks[hand] = tuple(segs)
        out.append(Demonstration(f"d{k}", tracks, draw(st.sampled_from([1.0, 0.1, 0.3, 2.0, 1 / 3]))))
    return out


@given(demos(), st.randoms())
@settings(max_examples=60, deadline=None)
def test_any_order_gives_the_same_model(ds, rnd):
    one = TemporalTaskModel()
    for d in ds:
        one.add(d)
    shuffled = ds[:]
    rnd.shuffle(shuffled)
    other = TemporalTaskModel()
    other.update(shuffled)  # batched, in another order
    assert one == other


@given(demos())
@settings(max_examples=40, deadline=None)
def test_save_load_round_trip(tmp_path_factory, ds):
    m = TemporalTaskModel(margin=0.2)
    m.update(ds)
    m.forbid("lift a", Relation.MEETS, "pour b")
    path = tmp_path_factory.mktemp("m") / "model.json"
    m.save(path)
    assert TemporalTaskModel.load(path) == m
    assert json.loads(path.read_text())["format"] == "ttm-model/1"


def test_save_is_atomic(tmp_path, monkeypatch):
    m = TemporalTaskModel()
    m.add(CEREALS_FIRST)
    path = tmp_path / "model.json"
    m.save(path)
    before = path.read_text()
    m.add(MILK_FIRST)

    def crash(fd):
        raise OSError("disk gone")

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(OSError):
        m.save(path)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.json"]  # no temporary left behind


@pytest.mark.parametrize("text, message", [
    ("", "empty file"), ("{", "malformed JSON"), ('{"format": "ttm-model/2"}', "not a ttm-model/1"),
    ('{"format": "ttm-model/1", "margin": 0.33}', "the document: missing key 'actions'"),
])
def test_bad_model_files(tmp_path, text, message):
    (tmp_path / "m.json").write_text(text)
    with pytest.raises(ModelError, match=message) as e:
        TemporalTaskModel.load(tmp_path / "m.json")
    assert "m.json" in str(e.value)


def test_margin_decides_the_relation():
    near = demo("n", left=[(0, 2, "lift", "a")], right=[(2.2, 4, "drop", "a")])
    soft, crisp = TemporalTaskModel(), TemporalTaskModel(margin=0)
    soft.add(near)
    crisp.add(near)
    assert soft.frequencies("lift a", "drop a")[Relation.MEETS] == 1
    assert crisp.frequencies("lift a", "drop a")[Relation.BEFORE] == 1


def _saved(tmp_path):
    m = TemporalTaskModel()
    m.update([CEREALS_FIRST, MILK_FIRST])
    m.save(tmp_path / "m.json")
    return json.loads((tmp_path / "m.json").read_text())


@pytest.mark.parametrize("change, message", [
    (lambda d: d["edges"][0].update(to=d["edges"][0]["from"]), "edge 0 ('pour cereals' -> 'pour cereals'): an edge joins two different actions"),
    (lambda d: d["edges"].append(dict(d["edges"][0])), "edge 1 ('pour cereals' -> 'pour milk'): an edge joins two different actions, once per pair"),
    (lambda d: d["edges"][0]["frequencies"].update(before="9"), "edge 0 ('pour cereals' -> 'pour milk'): frequency 'before' must be a number, got '9'"),
    (lambda d: d["edges"][0].update(to="pour tea"), "edge 0: 'to' names an unknown action 'pour tea'"),
    (lambda d: d.update(demonstrations=-1), "the document: 'demonstrations' must be an integer >= 0"),
    (lambda d: d.update(actions=None), "the document: 'actions' must be an array, got None"),
    (lambda d: d["actions"][1].pop("support"), "action 1: missing key 'support'"),
])
def test_bad_model_items_are_named(tmp_path, change, message):
    d = _saved(tmp_path)
    change(d)
    (tmp_path / "m.json").write_text(json.dumps(d))
    with pytest.raises(ModelError) as e:
        TemporalTaskModel.load(tmp_path / "m.json")
    assert str(e.value).startswith(f"{tmp_path / 'm.json'}: ") and message in str(e.value)
