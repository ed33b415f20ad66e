"""The synthetic generator: valid sets of the size the spec implies, every demonstration satisfying the spec
when re-related with ttm.allen.relate, clear errors for invalid specs, and the muesli dataset of Table V."""

import copy
import itertools
import json
import pathlib

import numpy as np
import pytest

from ttm.allen import relate
from ttm.demonstration import load_demonstrations
from ttm.errors import InputError
from ttm.structure import TaskStructure
from ttm.synthetic import (
    SpecError,
    TaskSpec,
    count_valid,
    ground_truth,
    hand_assignments,
    load_spec,
    orderings,
    random_variant,
    sample_demonstrations,
    valid_demonstrations,
    violations,
)

ROOT = pathlib.Path(__file__).parents[2]
MUESLI = ROOT / "tasks" / "muesli"
LR = ["left", "right"]


def spec_dict(**changes):
    """Two subtasks: a bimanual one (hold contains pour, lift meets pour) and a unimanual one after it."""
    d = {
        "format": "ttm-task-spec/1",
        "name": "small",
        "hands": LR,
        "subtasks": [
            {
                "name": "pour",
                "actions": [
                    {"verb": "lift", "object": "cup", "hands": LR, "duration": [1, 2]},
                    {"verb": "pour", "object": "cup", "hands": LR, "duration": [1, 3]},
                    {"verb": "hold", "object": "bowl", "hands": LR, "duration": [3, 8]},
                ],
                "constraints": [
                    {"from": "lift cup", "relation": "meets", "to": "pour cup"},
                    {"from": "hold bowl", "relation": "contains", "to": "pour cup"},
                ],
            },
            {
                "name": "clear",
                "actions": [
                    {"verb": "lift", "object": "bowl", "hands": LR, "duration": {"choices": [1, 2, 3]}},
                    {"verb": "drop", "object": "bowl", "hands": LR, "duration": [1, 2]},
                ],
                "constraints": [{"from": "lift bowl", "relation": "meets", "to": "drop bowl"}],
            },
        ],
        "precedence": [],
    }
    d.update(changes)
    return d


def check(spec: TaskSpec, demo) -> None:
    """Every stated relation holds between the two segments (each action occurs once here) and every
    precedence holds between the subtasks' time windows."""
    seg = {s.action: s for _, s in demo.segments}
    assert len(seg) == sum(len(t) for t in demo.tracks.values())
    for sub in spec.subtasks:
        for c in sub.constraints:
            x, y = seg[c.source], seg[c.target]
            assert relate((x.start, x.end), (y.start, y.end)) is c.relation, (demo.name, c)
    for a, b in spec.precedence:
        end_a = max(seg[x.name].end for x in spec.subtask(a).actions)
        start_b = min(seg[x.name].start for x in spec.subtask(b).actions)
        assert end_a < start_b


def test_valid_set_size_is_orders_times_hands_times_choices():
    spec = TaskSpec.from_dict(spec_dict())
    # 2 orders (no precedence) x 2 mirrored hand assignments x 2 (one thread, either hand) x 3 durations
    assert len(orderings(spec)) == 2
    assert len(hand_assignments(spec, "pour")) == 2
    assert len(hand_assignments(spec, "clear")) == 2
    assert count_valid(spec) == 2 * 2 * 2 * 3
    demos = list(valid_demonstrations(spec, seed=1))
    assert len(demos) == 24
    layouts = {
        (tuple(s.action for _, s in d.segments), tuple(sorted((s.action, t) for t, segs in d.tracks.items() for s in segs)),
         round(next(s.duration for _, s in d.segments if s.action == "lift bowl")))
        for d in demos
    }
    assert len(layouts) == 24  # all distinct: order x hands x discrete duration


def test_precedence_restricts_orders():
    spec = TaskSpec.from_dict(spec_dict(precedence=[{"from": "pour", "relation": "before", "to": "clear"}]))
    assert orderings(spec) == [("pour", "clear")]
    assert count_valid(spec) == 12
    for d in valid_demonstrations(spec):
        check(spec, d)


def test_concurrent_threads_get_different_hands():
    spec = TaskSpec.from_dict(spec_dict())
    for h in hand_assignments(spec, "pour"):
        assert h["lift cup"] == h["pour cup"] != h["hold bowl"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_sampled_demo_satisfies_the_spec(seed):
    spec = TaskSpec.from_dict(spec_dict(precedence=[{"from": "clear", "relation": "before", "to": "pour"}]))
    demos = sample_demonstrations(spec, 30, seed)
    for d in demos:
        check(spec, d)
        for track in d.tracks.values():  # one hand, one action at a time
            assert all(a.end <= b.start for a, b in zip(track, track[1:]))
    assert sample_demonstrations(spec, 30, seed) == demos  # seeded


@pytest.mark.parametrize(
    "relation", ["before", "meets", "overlaps", "starts", "finishes", "during", "equals",
                 "after", "met_by", "overlapped_by", "started_by", "finished_by", "contains"]
)
def test_any_allen_relation_is_realised(relation):
    d = spec_dict()
    d["subtasks"] = [{
        "name": "x",
        "actions": [{"verb": "a", "object": "p", "hands": LR, "duration": [1, 4]},
                    {"verb": "b", "object": "q", "hands": LR, "duration": [1, 4]}],
        "constraints": [{"from": "a p", "relation": relation, "to": "b q"}],
    }]
    spec = TaskSpec.from_dict(d)
    for demo in sample_demonstrations(spec, 20, seed=3):
        check(spec, demo)


def test_cyclic_precedence_is_an_error():
    d = spec_dict(precedence=[{"from": "pour", "relation": "before", "to": "clear"},
                              {"from": "clear", "relation": "before", "to": "pour"}])
    with pytest.raises(SpecError, match="cyclic precedence"):
        TaskSpec.from_dict(d)


def test_unrealisable_relation_is_an_error():
    d = spec_dict()
    d["subtasks"][0]["constraints"].append({"from": "pour cup", "relation": "before", "to": "lift cup"})
    with pytest.raises(SpecError, match="cannot be realised"):
        TaskSpec.from_dict(d)
    d = spec_dict()  # a 3-8 s hold cannot lie during a 1-3 s pour
    d["subtasks"][0]["constraints"][1]["relation"] = "during"
    with pytest.raises(SpecError, match="cannot be realised"):
        TaskSpec.from_dict(d)


def test_action_no_hand_may_do_is_an_error():
    d = spec_dict()
    d["subtasks"][1]["actions"][0]["hands"] = ["third_arm"]
    with pytest.raises(SpecError, match="no hand may do"):
        TaskSpec.from_dict(d)
    d = spec_dict()  # each action possible, but no single hand may do the whole meets chain
    d["subtasks"][1]["actions"][0]["hands"] = ["left"]
    d["subtasks"][1]["actions"][1]["hands"] = ["right"]
    with pytest.raises(SpecError, match="whole thread"):
        TaskSpec.from_dict(d)


def test_one_hand_cannot_do_two_concurrent_threads():
    d = spec_dict()
    for a in d["subtasks"][0]["actions"]:
        a["hands"] = ["left"]
    with pytest.raises(SpecError, match="no admissible hand assignment"):
        TaskSpec.from_dict(d)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(format="nope"), "not a ttm-task-spec/1"),
        (lambda d: d["subtasks"][0]["constraints"][0].update(relation="near"), "unknown Allen relation"),
        (lambda d: d["subtasks"][0]["constraints"][0].update(to="pour milk"), "no action 'pour milk'"),
        (lambda d: d["subtasks"][0]["actions"][0].update(duration=[3, 1]), "ends before it starts"),
        (lambda d: d.update(precedence=[{"from": "pour", "relation": "meets", "to": "clear"}]), "'before' only"),
        (lambda d: d.update(sync=0.5), "sync < margin < clearance"),
        (lambda d: d.update(hands="left"), "spec: 'hands' must be an array"),
        (lambda d: d["subtasks"][0]["actions"][0].update(verb="pick up"), "'verb' must be a name without spaces"),
        (lambda d: d["subtasks"].append(copy.deepcopy(d["subtasks"][0])), "duplicate subtask"),
        (lambda d: d["subtasks"][0]["actions"][1].pop("duration"), "subtask 'pour', action 1: missing key 'duration'"),
        (lambda d: d["subtasks"][1]["constraints"][0].pop("relation"), "subtask 'clear', constraint 0: missing key 'relation'"),
        (lambda d: d["subtasks"][1]["constraints"][0].update({"from": 3}), "constraint 0: 'from' must be a non-empty name, got 3"),
        (lambda d: d["subtasks"][1].update(actions={}), "subtask 'clear': 'actions' must be an array"),
        (lambda d: d.update(precedence=["pour before clear"]), "precedence 0: expected an object"),
        (lambda d: d.update(name=7), "spec: 'name' must be a non-empty name, got 7"),
        (lambda d: d.update(clearance="1"), "clearance: a time must be a number, got '1'"),
        (lambda d: d["subtasks"][1]["actions"][0].update(duration={"choices": [1, 2, 1]}), "repeats a value"),
    ],
)
def test_malformed_specs_name_the_fault(change, message):
    d = copy.deepcopy(spec_dict())
    change(d)
    with pytest.raises(SpecError, match=message) as e:
        TaskSpec.from_dict(d, "spec.json")
    assert isinstance(e.value, InputError) and str(e.value).startswith("spec.json")


def test_unknown_names_and_bad_orders_are_named():
    spec = TaskSpec.from_dict(spec_dict(precedence=[{"from": "pour", "relation": "before", "to": "clear"}]))
    with pytest.raises(KeyError, match="no subtask 'wash'"):
        hand_assignments(spec, "wash")
    with pytest.raises(KeyError, match="no action 'drop cup'"):
        spec.subtask("clear").action("drop cup")
    rng = np.random.default_rng(0)
    with pytest.raises(SpecError, match="violates the precedence"):
        random_variant(spec, rng, ("clear", "pour"))
    with pytest.raises(SpecError, match="each of the subtasks pour, clear once"):
        random_variant(spec, rng, ("pour", "wash"))
    assert random_variant(spec, rng, ("pour", "clear")).order == ("pour", "clear")


def test_spec_round_trips_through_json():
    spec = TaskSpec.from_dict(spec_dict())
    assert TaskSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec


def test_ground_truth_lists_the_stated_relations_and_reduced_precedence():
    spec = TaskSpec.from_dict(spec_dict(precedence=[{"from": "pour", "relation": "before", "to": "clear"}]))
    gt = ground_truth(spec)
    pour = gt.subtask("pour")
    assert pour.kind == "bimanual" and pour.threads == (("lift cup", "pour cup"), ("hold bowl",))
    assert pour.relation("hold bowl", "pour cup").value == "contains"
    assert gt.subtask("clear").kind == "unimanual"
    assert gt.precedence == (("S1", "S2"),)


# -- the muesli dataset ---------------------------------------------------------------------------

TABLE_V = {
    ("pour_cereals", "cut_banana", "pour_banana", "pour_milk"): 17,
    ("cut_banana", "pour_banana", "pour_cereals", "pour_milk"): 15,
    ("cut_banana", "pour_banana", "pour_milk", "pour_cereals"): 10,
    ("pour_milk", "pour_cereals", "cut_banana", "pour_banana"): 8,
    ("pour_cereals", "pour_milk", "cut_banana", "pour_banana"): 5,
    ("pour_milk", "cut_banana", "pour_banana", "pour_cereals"): 3,
    ("cut_banana", "pour_cereals", "pour_banana", "pour_milk"): 1,
    ("cut_banana", "pour_milk", "pour_cereals", "pour_banana"): 1,
}
EFFECTIVE = {"cut banana": "cut_banana", "pour cutting_board": "pour_banana", "pour cereals": "pour_cereals",
             "pour milk": "pour_milk"}


def test_muesli_files_follow_table_v():
    demos = load_demonstrations(MUESLI / "demonstrations")
    assert len(demos) == 60
    counts = {}
    for d in demos:
        order = tuple(EFFECTIVE[s.action] for _, s in d.segments if s.action in EFFECTIVE)
        counts[order] = counts.get(order, 0) + 1
    assert counts == TABLE_V
    spec = load_spec(MUESLI / "spec.json")  # every demonstration satisfies the spec's constraints
    assert all(violations(spec, d) == [] for d in demos)
    # both hand assignments occur
    cut_hands = {next(t for t, segs in d.tracks.items() if any(s.action == "cut banana" for s in segs)) for d in demos}
    assert cut_hands == {"left", "right"}


def test_muesli_is_reproducible(tmp_path):
    from tasks.muesli.generate import main

    main(["--out", str(tmp_path)])
    for f in itertools.chain(["ground_truth.json", "spec.json"], (f"demonstrations/take_{i:02d}.json" for i in range(60))):
        assert (tmp_path / f).read_text() == (MUESLI / f).read_text(), f


def test_muesli_ground_truth_is_cut_banana_before_pour_banana_only():
    gt = TaskStructure.from_dict(json.loads((MUESLI / "ground_truth.json").read_text()))
    names = {s.id: s.name for s in gt.subtasks}
    assert [(names[a], names[b]) for a, b in gt.precedence] == [("cut_banana", "pour_banana")]
    assert gt.subtask("cut_banana").relation("hold banana", "cut banana").value == "contains"


# -- the motor disassembly dataset ----------------------------------------------------------------

MOTOR = ROOT / "tasks" / "motor_disassembly"


def test_motor_valid_set_has_216_demonstrations():
    spec = load_spec(MOTOR / "spec.json")
    assert len(orderings(spec)) == 2
    assert [len(hand_assignments(spec, s.name)) for s in spec.subtasks] == [2, 2]
    assert count_valid(spec) == 2 * 2 * 2 * 3 * 3 * 3 == 216
    demos = load_demonstrations(MOTOR / "demonstrations")
    assert len(demos) == 216
    for d in demos:
        check(spec, d)
    firsts = {d.segments[0][1].action for d in demos}  # the hold starts each subtask; both come first
    assert firsts == {"hold motor", "hold gearbox"}


def test_motor_files_are_the_generator_output(tmp_path):
    from tasks.motor_disassembly.generate import main

    main(["--out", str(tmp_path)])
    for f in ["ground_truth.json", "demonstrations/motor_000.json", "demonstrations/motor_215.json"]:
        assert (tmp_path / f).read_text() == (MOTOR / f).read_text(), f


def test_motor_ground_truth_has_no_order_between_subtasks():
    gt = TaskStructure.from_dict(json.loads((MOTOR / "ground_truth.json").read_text()))
    assert gt.precedence == ()
    assert [s.kind for s in gt.subtasks] == ["bimanual", "bimanual"]
    assert gt.subtask("housing").relation("hold motor", "unscrew housing").value == "contains"


def test_branching_meets_chain_is_an_error():
    d = spec_dict()  # lift cup and hold bowl would both end where pour cup starts, in one hand
    d["subtasks"][0]["constraints"].append({"from": "hold bowl", "relation": "meets", "to": "pour cup"})
    with pytest.raises(SpecError, match="branches"):
        TaskSpec.from_dict(d)


def test_unknown_spec_keys_are_errors():
    from ttm.synthetic import SpecError, TaskSpec

    d = {"format": "ttm-task-spec/1", "name": "x", "subtasks": [{"name": "a", "actions": [{"verb": "lift", "object": "o", "duration": [1, 2]}]}],
         "before": [{"from": "a", "to": "a"}]}
    with pytest.raises(SpecError, match="unknown key 'before' \\(known: format, name, subtasks, clearance"):
        TaskSpec.from_dict(d)
