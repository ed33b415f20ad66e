"""The typed action: verb and object, written as one "verb object" name in every format."""

import dataclasses
import json
import random

import pytest

import ttm
from ttm.action import Action, main_object
from ttm.demonstration import Demonstration, Segment
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.structure import Subtask, TaskStructure


def test_parse_and_str_round_trip():
    assert Action.parse("pour milk") == Action("pour", "milk") == ttm.Action("pour", "milk")
    assert Action.parse("idle") == Action("idle") and Action.parse("idle").object is None
    assert Action.parse("place cutting board") == Action("place", "cutting board")  # the object is the rest
    for name in ("pour milk", "idle", "place cutting board", "lift soy_milk"):
        assert str(Action.parse(name)) == name


def test_frozen_hashable_and_ordered_like_the_names():
    a = Action("pour", "milk")
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.verb = "lift"  # type: ignore[misc]
    assert len({a, Action("pour", "milk"), Action("pour")}) == 2
    rng = random.Random(3)
    words = ["a", "ab", "pour", "pour_x", "lift", "b!"]
    names = {rng.choice(words) + rng.choice(["", " " + rng.choice(words)]) for _ in range(200)}
    assert [str(x) for x in sorted(Action.parse(n) for n in names)] == sorted(names)
    assert Action("idle") < Action("idle", "x") and not Action("b") < Action("a", "z")


@pytest.mark.parametrize("verb, obj", [("", None), ("pick up", "x"), (None, "x"), ("lift", "")])
def test_a_name_that_would_not_read_back_is_refused(verb, obj):
    with pytest.raises(ValueError, match="action's"):
        Action(verb, obj)


def test_main_object_counts_objects_and_breaks_ties_by_name():
    assert main_object(map(Action.parse, ["lift milk", "pour milk", "hold bowl"])) == "milk"
    assert main_object(map(Action.parse, ["hold bowl", "pour milk"])) == "bowl"
    assert main_object([Action("idle")]) is None


def test_subtask_object_and_typed_actions():
    s = Subtask("S1", "milk", ("hold bowl", "lift milk", "place milk", "pour milk"), (("lift milk", "pour milk", "place milk"), ("hold bowl",)), "bimanual")
    assert s.object == "milk"
    assert s.typed_actions[0] == Action("hold", "bowl")
    assert Subtask("S2", "idle", ("idle",), (("idle",),), "unimanual").object is None


def test_formats_still_hold_names():
    demo = Demonstration("d", {"left": (Segment(0, 1, "lift", "milk"), Segment(1, 2, "pour", "milk")), "right": (Segment(0, 2, "hold", "bowl"),)})
    model = TemporalTaskModel()
    model.update([demo] * 3)
    doc = json.loads(model.dumps())
    assert [a["name"] for a in doc["actions"]] == ["hold bowl", "lift milk", "pour milk"]
    structure = infer(model)
    again = TaskStructure.from_dict(json.loads(json.dumps(structure.to_dict())))
    assert again == structure and {s.object for s in again.subtasks} <= {"milk", "bowl"}


def test_parse_makes_one_action_per_name_and_still_refuses_bad_names():
    assert Action.parse("pour milk") is Action.parse("pour milk") == Action("pour", "milk")
    assert Action.parse("idle") is Action.parse("idle") and Action.parse("idle").object is None
    for _ in range(2):  # a refusal is not remembered as an action
        with pytest.raises(ValueError, match="verb"):
            Action.parse(" milk")
