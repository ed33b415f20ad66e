"""The ``ttm-model/1`` text: written and read as columns, byte for byte what ``json.dumps`` wrote before."""

import hashlib
import json
import random

import pytest
from hypothesis import given, settings

from benchmarks.bench_core import _task_demos
from benchmarks.bench_model import distinct, simultaneous
from tests.ttm.structure_cases import BIMACS
from tests.ttm.test_model import demos as random_demos
from ttm import model as model_module
from ttm.demonstration import Demonstration, Segment, load_demonstrations
from ttm.model import ModelError, TemporalTaskModel
from ttm.model_file import read_edges

DATASETS = {
    "cleanup": "tasks/cleanup/demonstrations",
    "muesli": "tasks/muesli/demonstrations",
    "motor": "tasks/motor_disassembly/demonstrations",
    "kit": BIMACS,
}

# sha256 of the files that the writer before the column writer (json.dumps(to_dict(), indent=1), commit 261896f)
# wrote for the models that models() makes.
DIGESTS = {
    "cleanup": "d148b0e8376d16851335f5c6f166aed1f830f6208c99176af1d66585d17b8578",
    "cleanup_forbid": "bd8cb7a0c411aa2a91cbe11681684fbba98d7aea22591572f3a3efcff29f2b4e",
    "cleanup_weighted": "36e9045cce784c6d19a9313eae77f3adf9bbac73263d79f908f34dc88eb4cdd5",
    "distinct300": "c250a8c247008e3617bf9d21c9241c14875a42f6ea6380f08877dfaaab03cf1e",
    "empty": "ae95b6c34225e6b5bdea1cd1870a31169f07c1d3b72e686a8cf36d7f0d0d6cff",
    "kit": "718553c8bb5d449db02099901f0f1adfe2f4146da3c07b25ce2c3370eb15862c",
    "kit_forbid": "048ae0dc16499532128274ff9a385792024ac1d0be553bfecbd3f983c2705c70",
    "kit_weighted": "dfc7b8b5115034ebed69a67653bb0b6c5248376096bc4d3daf7d98982f6d0b85",
    "motor": "6f232e5b83ebf3470e540eb52f24771db28081d00d5d0795ac2f14ba92a2d243",
    "motor_forbid": "9e0b95c373af5956be3cb8578c194b6e031fc88e89714c11f6e6528c7c940629",
    "motor_weighted": "0e5932e718b1538ff0e5280bd67751767720b022258a033298f90dd6d57dd3a2",
    "muesli": "c7459a57ed11be261e5f770085258e8ff2454b43a76ad641c8d3c4349354d0a4",
    "muesli_forbid": "ac5791a244304ef153439b637a746c1ba4ff3eed07cbc8edc017b18ac69b80ad",
    "muesli_weighted": "d89d3bc9e6e134dd1b1cd2cd11880f41068f033c1f5caf29933df71a710c14b2",
    "one_action": "0497520c060596414e4d169b2a8bdc8567e1a9fe61a3fd401b741e39b06ca40b",
    "sim300": "ef5c83c5205f263cd5a20430b1a5c319ee975f8cf1736d381b9f3969b19a4760",
    "task100": "cf3cd5e040991b0a3fa0fb21c3bf448fdd2f24a328cf3d63c61ee7f0dd3867d9",
    "unicode_forbid": "f7c0b097cd3dee60766779ece7300c242c918ca3912d0d1f6399142cb9ad4289",
}


def _unicode_model():
    d = Demonstration("u", {"l": (Segment(0, 1, "pöur", 'm"ilk'), Segment(1, 2, "cut", "bän\\ana")),
                            "r": (Segment(0.2, 3, "hold", "bowl"),)})
    m = TemporalTaskModel()
    m.update([d, d])
    m.forbid("pöur m\"ilk", "meets", "cut bän\\ana")  # the edge keeps no frequency: "frequencies": {}
    return m


def models():
    """The models of DIGESTS, as they were made when the digests were taken."""
    out = {}
    for name, path in DATASETS.items():
        demos = load_demonstrations(path)
        m = TemporalTaskModel()
        m.update(demos)
        out[name] = m
        m = TemporalTaskModel(margin=0.5)
        m.update(demos, weight=2.5)
        out[name + "_weighted"] = m
        m = TemporalTaskModel()
        for k, d in enumerate(demos):
            m.add(d, weight=[1, 0.3, 7, 0][k % 4])
        a, b = sorted(m.actions)[:2]
        m.forbid(a, "before", b)
        m.forbid(b, "equals", a)
        m.forbid("never seen", "after", a)
        out[name + "_forbid"] = m
    out["unicode_forbid"] = _unicode_model()
    out["empty"] = TemporalTaskModel()
    out["one_action"] = TemporalTaskModel()
    out["one_action"].add(Demonstration("one", {"l": (Segment(0, 1, "a", "x"),)}))
    for name, demos in (("sim300", simultaneous(300)), ("distinct300", distinct(300, 10)),
                        ("task100", _task_demos(random.Random(1), 100, 30))):
        out[name] = TemporalTaskModel()
        out[name].update(demos)
    return out


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    out = {}
    for name, m in models().items():
        m.save(folder / f"{name}.json")
        out[name] = (m, folder / f"{name}.json")
    return out


def test_files_are_byte_for_byte_those_of_the_json_writer(saved):
    assert set(saved) == set(DIGESTS)
    for name, (m, path) in saved.items():
        data = path.read_bytes()
        assert hashlib.sha256(data).hexdigest() == DIGESTS[name], name
        assert m.dumps() == json.dumps(m.to_dict(), indent=1) + "\n" == data.decode()


def test_the_column_reader_gives_the_model_of_the_document_reader(saved):
    for name, (m, path) in saved.items():
        data = path.read_bytes()
        if name not in ("empty", "one_action"):  # without edges, the document reader reads it
            assert read_edges(data, "") is not None, name
        loaded, general = TemporalTaskModel.load(path), TemporalTaskModel.from_dict(json.loads(data))
        assert loaded == general, name  # (a pair shown only at weight 0 is not written: _forbid differ from m)
        assert loaded._peak == general._peak and loaded.dumps() == data.decode()


@given(random_demos())
@settings(max_examples=40, deadline=None)
def test_any_model_writes_the_json_document(ds):
    m = TemporalTaskModel(margin=0.25)
    m.update(ds)
    m.forbid("lift a", "meets", "pour b")
    m.forbid("pour", "before", "hold a")
    text = m.dumps()
    assert text == json.dumps(m.to_dict(), indent=1) + "\n"
    assert TemporalTaskModel.from_dict(json.loads(text)) == m
    edges = read_edges(text.encode(), "")
    assert edges is not None or '"edges": []' in text
    if edges is not None:
        assert TemporalTaskModel._from_columns(*edges) == m


def _kit_doc():
    m = TemporalTaskModel()
    m.update(load_demonstrations(DATASETS["kit"]))
    m.forbid("lift bowl", "before", "pour bottle")
    return m.to_dict()


def _edge(d, k=0):
    return d["edges"][k]


TAMPERED = [
    lambda d: _edge(d).update(to=_edge(d)["from"]),
    lambda d: d["edges"].append(dict(_edge(d))),
    lambda d: _edge(d).update(to="pour tea"),
    lambda d: _edge(d).update(together=d["total_weight"] + 1),
    lambda d: _edge(d).update(together=0),
    lambda d: _edge(d, 5).update(together=1e-9),
    lambda d: next(a for a in d["actions"] if a["name"] == _edge(d, 3)["from"]).update(support=0.5),
    lambda d: _edge(d, 2).update(first_before=[d["demonstrations"], 1]),
    lambda d: _edge(d, 2).update(first_before=[d["demonstrations"] + 1, 0]),
    lambda d: _edge(d, 2).update(first_before=[1.0, 0]),
    lambda d: _edge(d, 4).update(frequencies={"before": _edge(d, 4)["together"] / 2}),
    lambda d: _edge(d, 4)["frequencies"].update(before=1e20),
    lambda d: _edge(d, 4)["frequencies"].update(before=-1.0),
    lambda d: _edge(d, 4)["frequencies"].update(near=1.0),
    lambda d: _edge(d, 4)["frequencies"].update(before="1.0"),
    lambda d: d["forbidden"][0].update(to=d["forbidden"][0]["from"]),
    lambda d: d["actions"][0].update(support=d["total_weight"] + 1),
    lambda d: d.update(margin=1e7),
]


@pytest.mark.parametrize("change", range(len(TAMPERED)))
def test_a_tampered_file_is_refused_alike_in_either_layout(tmp_path, change):
    d = _kit_doc()
    TAMPERED[change](d)
    messages = []
    for layout in ({"indent": 1}, {}):  # as ttm learn writes it (read as columns), and on one line
        path = tmp_path / "m.json"
        path.write_text(json.dumps(d, **layout) + "\n")
        with pytest.raises(ModelError) as e:
            TemporalTaskModel.load(path)
        messages.append(str(e.value))
    assert messages[0] == messages[1] and messages[0].startswith(f"{tmp_path / 'm.json'}: ")


def _text_edit(text, old, new, count=1):
    assert old in text
    return text.replace(old, new, count)


@pytest.mark.parametrize("edit, accepted", [
    (lambda t: _text_edit(t, '"together": 2.0', '"together": 2'), True),  # an integer: read as a document
    (lambda t: _text_edit(t, '"from": "cut b\\u00e4n\\\\ana"', '"from": "cut b\\u00e4n\\u005cana"'), True),  # another escape
    (lambda t: _text_edit(t, '"from": "cut b\\u00e4n\\\\ana"', '"from": " cut b\\u00e4n\\\\ana "'), True),  # spaces around
    (lambda t: _text_edit(t, '    "during": 2.0\n', '    "during": 2.0,\n    "during": 2.0\n'), False),  # a key twice
    (lambda t: _text_edit(t, '"during": 2.0', '"during": 1e999'), False),  # not finite
    (lambda t: _text_edit(t, '"during": 2.0', '"during": 02.0'), False),  # not JSON
    (lambda t: _text_edit(t, '  },\n  {\n   "from"', '  },\n\n  {\n   "from"'), True),  # a blank line between two edges
    (lambda t: _text_edit(t, '  },\n  {\n   "from"', '  }\n  {\n   "from"'), False),  # no comma
    (lambda t: _text_edit(t, '  },\n  {\n   "name"', '  },\n\n  {\n   "name"'), None),  # the actions: read by json
])
def test_other_layouts_are_read_as_documents(tmp_path, edit, accepted):
    m = _unicode_model()
    text = edit(m.dumps())
    path = tmp_path / "m.json"
    path.write_text(text)
    assert (read_edges(text.encode(), "") is None) == (accepted is not None)
    if accepted is not False:
        assert TemporalTaskModel.load(path) == m
    else:
        with pytest.raises(ModelError, match=f"^{path}: "):
            TemporalTaskModel.load(path)


def test_a_model_beyond_the_document_limit_is_read_only_as_written(tmp_path, monkeypatch):
    m = TemporalTaskModel()
    m.update(simultaneous(40))
    m.save(tmp_path / "m.json")
    size = (tmp_path / "m.json").stat().st_size
    monkeypatch.setattr(model_module, "MAX_BYTES", size // 2)
    assert TemporalTaskModel.load(tmp_path / "m.json") == m  # as ttm learn writes it: read as columns
    (tmp_path / "m.json").write_text(json.dumps(m.to_dict(), indent=2))
    with pytest.raises(ModelError, match="larger than"):
        TemporalTaskModel.load(tmp_path / "m.json")
    monkeypatch.setattr(model_module, "MAX_MODEL_BYTES", size // 2)
    m.save(tmp_path / "m.json")
    with pytest.raises(ModelError, match="larger than"):
        TemporalTaskModel.load(tmp_path / "m.json")


def test_a_save_that_fails_mid_way_keeps_the_old_file(tmp_path, monkeypatch):
    m = TemporalTaskModel()
    m.update(simultaneous(10))
    m.save(tmp_path / "m.json")
    before = (tmp_path / "m.json").read_bytes()
    m.update(simultaneous(12))

    def failing(self):
        yield "{\n"
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(TemporalTaskModel, "chunks", failing)
    with pytest.raises(OSError, match="m.json"):
        m.save(tmp_path / "m.json")
    assert (tmp_path / "m.json").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]


def test_a_frequency_above_together_cannot_be_told_from_a_recurring_action():
    # Issue 10 asks to refuse "frequencies above together" where the format allows it. ttm-model/1 keeps no
    # count of occurrences per demonstration, and an action that recurs relates each occurrence: the file
    # of a model whose action recurs is, byte for byte, the file of a model where it does not, tampered.
    once = Demonstration("once", {"l": (Segment(0, 0.5, "lift", "a"),), "r": (Segment(2, 3, "pour", "b"),)})
    twice = Demonstration("twice", {"l": (Segment(0, 0.5, "lift", "a"), Segment(1, 1.5, "lift", "a")),
                                    "r": (Segment(2, 3, "pour", "b"),)})
    honest, recurring = TemporalTaskModel(), TemporalTaskModel()
    honest.add(once)
    recurring.add(twice)
    tampered = _text_edit(honest.dumps(), '"before": 1.0', '"before": 2.0')
    assert tampered == recurring.dumps() and '"together": 1.0' in tampered
    assert TemporalTaskModel.from_dict(json.loads(tampered)) == recurring
