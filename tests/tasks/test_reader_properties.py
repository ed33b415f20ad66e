"""Property tests: random JSON, and valid documents with one random part changed, fed into every reader.
A reader either returns a valid object (one the rest of the program can use) or raises its input error;
nothing else, ever (issue 10)."""

import copy
import json
import pathlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bt_nodes.ticklog import read_tick_log
from robot_sim.scene import SceneError, scene_from_dict
from ttm.demonstration import Demonstration, DemonstrationError, bimacs_from_dict, load_demonstrations
from ttm.errors import InputError
from ttm.files import parse_json
from ttm.inference import infer
from ttm.model import ModelError, TemporalTaskModel
from ttm.structure import TaskStructure
from ttm.synthetic import SpecError, TaskSpec


def _model():
    m = TemporalTaskModel()
    m.update(load_demonstrations("tasks/cleanup/demonstrations"))
    m.forbid("lift rusk", "before", "lift soy_milk")
    return m.to_dict()


def _file(path):
    return json.loads(pathlib.Path(path).read_text())


LOG_RECORD = {"tick": 3, "root": "1", "tip": "2", "visited_path": ["1", "2"], "behaviours": {
    "1": {"id": "1", "name": "clean up", "status": "RUNNING", "children": ["2"], "data": {"Feedback": "x"}},
    "2": {"id": "2", "name": "lift rusk", "status": "RUNNING", "message": "moving"}}}

VALID = {
    "demonstration": _file("tasks/cleanup/demonstrations/human_1.json"),
    "bimacs": {"right_hand": [0, 3, 30, 4, 60, 5, 75], "left_hand": [0, 5, 90], "objects": {"right_hand": [0, "cup", None]}},
    "model": _model(),
    "task spec": _file("tasks/muesli/spec.json"),
    "ground truth": _file("tasks/muesli/ground_truth.json"),
    "tick log": LOG_RECORD,
    "scene": _file("tasks/cleanup/scene.json"),
}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**400), 10**400) | st.sampled_from([10**4000, -(2**1023)])
    | st.floats() | st.text(max_size=12)
    | st.sampled_from(["", "lift", "lift cup", "left", "before", "x\ny", "S1", "rusk", "#ffffff"]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=10), inner, max_size=4),
    max_leaves=20,
)


def _paths(value, path=()):
    yield path
    children = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for k, v in children:
        yield from _paths(v, path + (k,))


@st.composite
def mutated(draw, doc):
    """``doc`` with one to three random parts replaced by random JSON or another number, deleted, or given an
    extra key or item."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        path = draw(st.sampled_from(paths))
        if not path:
            return draw(json_values)
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add", "number"]))
        if op == "number" or isinstance(parent[path[-1]], (int, float)) and not isinstance(parent[path[-1]], bool):
            parent[path[-1]] = draw(st.integers(0, 12) | st.floats(-1, 1e4, allow_nan=False) | st.just(10**30))
        elif op == "replace":
            parent[path[-1]] = draw(json_values)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(max_size=8))] = draw(json_values)
        else:
            parent.append(draw(json_values))
    return doc


def _demonstration(doc, tmp):
    return Demonstration.from_dict(doc, "d.json")


def _bimacs(doc, tmp):
    return bimacs_from_dict(doc, "take", file="t.json")


def _model_reader(doc, tmp):
    model = TemporalTaskModel.from_dict(doc, "m.json")
    infer(model)  # a model that loads can be used
    assert TemporalTaskModel.from_dict(model.to_dict()) == model
    return model


def _spec(doc, tmp):
    return TaskSpec.from_dict(doc, "spec.json")


def _truth(doc, tmp):
    return TaskStructure.from_dict(doc)


def _tick_log(doc, tmp):
    path = tmp / "l.jsonl"
    path.write_text(json.dumps(doc) + "\n")
    return read_tick_log(path)


def _scene(doc, tmp):
    from robot_sim.world import build_spec

    scene = scene_from_dict(doc, "s.json")
    build_spec(scene).compile()  # a scene that validates is one MuJoCo can build
    return scene


READERS = {
    "demonstration": (_demonstration, DemonstrationError),
    "bimacs": (_bimacs, DemonstrationError),
    "model": (_model_reader, ModelError),
    "task spec": (_spec, SpecError),
    "ground truth": (_truth, InputError),
    "tick log": (_tick_log, InputError),
    "scene": (_scene, SceneError),
}

SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                             HealthCheck.too_slow])


def _reads_or_refuses(reader, documents, tmp_path):
    read, error = READERS[reader]

    @SETTINGS
    @given(documents)
    def check(doc):
        try:
            read(doc, tmp_path)
        except error:
            pass

    check()


@pytest.mark.parametrize("reader", READERS)
def test_every_reader_either_reads_or_refuses_random_json(reader, tmp_path):
    _reads_or_refuses(reader, json_values, tmp_path)


@pytest.mark.parametrize("reader", READERS)
def test_every_reader_either_reads_or_refuses_a_changed_valid_document(reader, tmp_path):
    READERS[reader][0](copy.deepcopy(VALID[reader]), tmp_path)  # the base document is valid
    _reads_or_refuses(reader, mutated(VALID[reader]), tmp_path)


@SETTINGS
@given(st.text(max_size=200) | json_values.map(json.dumps) | st.builds(lambda n: "[" * n + "]" * n, st.integers(0, 5000)))
def test_parsing_any_text_gives_a_document_or_an_input_error(text):
    try:
        parse_json(text, "f.json")
    except InputError as e:
        assert str(e).startswith("f.json: ") and "\n" not in str(e)[:300]
