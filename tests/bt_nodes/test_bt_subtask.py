"""Subtask subtrees and build_tree on the fake robot: the paper's clean-up run, threads, hands, skills."""

import py_trees
import pytest
from py_trees.common import Status

from bt_fakes import World, bimanual, cleanup_structure, cleanup_world, lift_drop, tick_until_done
from bt_nodes import MissingSkillError, SubtaskParallel, TreeBuildError, Thread, build_tree, subtask_tree
from ttm.allen import Relation
from ttm.structure import Subtask, TaskStructure


def test_paper_cleanup_cereal_bars_not_visible_then_soy_milk_cereal_bars_rusk():
    """Section V-C: the soy milk hides the cereal bars and lies on the rusk."""
    world = cleanup_world()
    root = build_tree(cleanup_structure(), world.skills(), name="clean up")
    world.tick = 1
    root.tick_once()
    assert world.events[:3] == [
        (1, "start", "lift cereal_bars", "right"),
        (1, "fail", "lift cereal_bars", None),
        (1, "start", "lift soy_milk", "right"),  # the fallback starts in the same tick
    ]
    assert root.deferred == {"cereal_bars": "not visible"}
    tick_until_done(root, world=world)
    assert root.status == Status.SUCCESS
    assert root.done == ("soy_milk", "cereal_bars", "rusk")
    assert world.in_box == ["soy_milk", "cereal_bars", "rusk"]
    assert world.of("end") == [f"{v} {o}" for o in ("soy_milk", "cereal_bars", "rusk") for v in ("lift", "drop")]
    assert root.attempts == {"cereal_bars": 1, "soy_milk": 1, "rusk": 1}  # not visible: a wait, no attempt spent
    assert [(a.child, a.status, a.reason) for a in root.history][:2] == [
        ("cereal_bars", "deferred", "not visible"), ("soy_milk", "success", "")]


def test_paper_cleanup_with_the_strict_model_deadlocks_with_a_reason():
    """Before the human demonstration: cereal bars before soy milk before rusk, so no way round."""
    strict = TaskStructure(subtasks=cleanup_structure().subtasks, precedence=(("S1", "S2"), ("S2", "S3")))
    world = cleanup_world()
    root = build_tree(strict, world.skills(), clock=lambda: world.tick)
    tick_until_done(root, world=world)
    assert root.status == Status.FAILURE  # nothing else can progress: each wait counts, a tick apart
    assert [(a.status, a.end_tick) for a in root.history] == [("failure", 1), ("failure", 2), ("failure", 3)]
    assert root.feedback_message == (
        "deadlock: cereal_bars failed 3 times (not visible); soy_milk waits for cereal_bars; rusk waits for soy_milk"
    )
    assert world.in_box == []


def test_subtrees_are_named_by_subtask_and_unimanual_ones_are_sequences():
    world = World()
    root = build_tree(cleanup_structure(), world.skills())
    assert [c.name for c in root.children] == ["cereal_bars", "soy_milk", "rusk"]
    first = root.children[0]
    assert isinstance(first, py_trees.composites.Sequence) and isinstance(first, Thread)
    assert [c.name for c in first.children] == ["acquire hand (cereal_bars)", "lift cereal_bars", "drop cereal_bars"]


def test_a_missing_skill_is_an_error_at_build_time_naming_every_action():
    world = World()
    skills = {"lift": world.skills()["lift"]}
    with pytest.raises(MissingSkillError) as e:
        build_tree(cleanup_structure(), skills)
    assert str(e.value) == (
        "no skill for 'drop cereal_bars' (subtask cereal_bars), 'drop soy_milk' (subtask soy_milk), "
        "'drop rusk' (subtask rusk); skills exist for: lift"
    )


def test_a_skill_that_returns_no_behaviour_is_a_type_error():
    with pytest.raises(TypeError, match="the skill for 'lift' returned NoneType for 'lift rusk'"):
        subtask_tree(lift_drop("S1", "rusk"), {"lift": lambda a, o, h: None, "drop": lambda a, o, h: None})


def run_subtask(subtask: Subtask, **durations: int) -> tuple[World, py_trees.behaviour.Behaviour, dict[str, int]]:
    """Run a subtask to SUCCESS; also return the tick each thread succeeded in."""
    world = World(durations={k.replace("_", " "): v for k, v in durations.items()})
    tree = subtask_tree(subtask, world.skills())
    ends: dict[str, int] = {}
    for n in range(1, 30):
        world.tick = n
        tree.tick_once()
        for thread in tree.children:
            if thread.status == Status.SUCCESS:
                ends.setdefault(thread.name, n)
        if tree.status != Status.RUNNING:
            break
    assert tree.status == Status.SUCCESS
    return world, tree, ends


def when(world: World, event: str, action: str) -> int:
    return next(t for t, e, a, _ in world.events if e == event and a == action)


def test_equals_starts_and_ends_together():
    world, tree, ends = run_subtask(bimanual(Relation.EQUALS), hold_bowl=1, pour_milk=3)
    assert isinstance(tree, SubtaskParallel) and tree.name == "milk"
    assert when(world, "start", "hold bowl") == when(world, "start", "pour milk")
    # the hold skill ends first; its gate holds the thread's end until the pour ended
    assert when(world, "end", "hold bowl") < when(world, "end", "pour milk")
    assert ends["milk thread 1"] == ends["milk thread 2"] > when(world, "end", "pour milk")


def test_starts_starts_together():
    world, _, _ = run_subtask(bimanual(Relation.STARTS), lift_milk=3)
    assert when(world, "start", "hold bowl") == when(world, "start", "pour milk") > when(world, "end", "lift milk")


def test_during_the_inner_starts_after_the_outer_started_and_the_outer_ends_after_the_inner():
    world, tree, ends = run_subtask(bimanual(Relation.CONTAINS), lift_milk=1, hold_bowl=1)  # pour milk during hold bowl
    assert when(world, "start", "hold bowl") < when(world, "start", "pour milk")
    assert ends["milk thread 1"] > when(world, "end", "pour milk")  # the bowl is held until the pour ended
    gate = next(n for n in tree.iterate() if n.name == "sync hold bowl")
    assert gate.status == Status.SUCCESS


def test_overlaps_the_later_one_starts_after_the_earlier_one_started():
    world, _, _ = run_subtask(bimanual(Relation.OVERLAPPED_BY), lift_milk=1)  # pour milk overlaps hold bowl
    assert when(world, "start", "pour milk") < when(world, "start", "hold bowl")


def test_finished_by_ends_together():
    world, _, ends = run_subtask(bimanual(Relation.FINISHED_BY), hold_bowl=1, pour_milk=4)  # pour finishes hold
    assert ends["milk thread 1"] == ends["milk thread 2"]
    assert when(world, "start", "hold bowl") < when(world, "start", "pour milk")


def test_threads_of_a_bimanual_subtask_hold_one_arm_each_and_release_them():
    world, _, _ = run_subtask(bimanual(Relation.EQUALS))
    arms = {a: arm for _, e, a, arm in world.events if e == "start"}
    assert arms == {"hold bowl": "right", "lift milk": "left", "pour milk": "left"}
    assert py_trees.blackboard.Blackboard.get("/hands/holders") == {"right": None, "left": None}


def test_a_skill_may_decide_its_arm():
    world = World()

    def lift_left(action, obj, hand):
        hand.prefer = "left"
        return world.skills()["lift"](action, obj, hand)

    tree = subtask_tree(lift_drop("S1", "rusk"), {"lift": lift_left, "drop": world.skills()["drop"]})
    tick_until_done(tree, world=world)
    assert {arm for _, e, _, arm in world.events if e == "start"} == {"left"}


def test_a_thread_waits_for_a_free_arm():
    py_trees.blackboard.Blackboard.set("/hands/holders", {"right": "someone", "left": "someone else"})
    world = World()
    tree = subtask_tree(lift_drop("S1", "rusk"), world.skills())
    tree.tick_once()
    assert tree.status == Status.RUNNING and world.events == []
    assert tree.children[0].feedback_message == "waiting for a free arm (right: someone, left: someone else)"
    py_trees.blackboard.Blackboard.set("/hands/holders", {"right": None, "left": "someone else"})
    tick_until_done(tree, world=world)
    assert tree.status == Status.SUCCESS


def test_a_thread_switches_arms_only_to_a_free_one_and_gives_the_first_back():
    from bt_nodes.hands import HandSlot, hand_table, release_hand, switch_hand

    table = hand_table(py_trees.behaviours.Dummy("hand-over"))
    slot = HandSlot("tea")
    slot.side = "right"
    py_trees.blackboard.Blackboard.set("/hands/holders", {"right": "tea", "left": "jam"})
    assert not switch_hand(table, slot, "left")  # held by another thread: nothing changes
    assert slot.side == "right" and py_trees.blackboard.Blackboard.get("/hands/holders") == {"right": "tea", "left": "jam"}
    py_trees.blackboard.Blackboard.set("/hands/holders", {"right": "tea", "left": None})
    assert switch_hand(table, slot, "left")
    assert slot.side == "left" and py_trees.blackboard.Blackboard.get("/hands/holders") == {"right": None, "left": "tea"}
    release_hand(table, slot)  # the thread ends: the arm it went on with is free again
    assert slot.side is None and py_trees.blackboard.Blackboard.get("/hands/holders") == {"right": None, "left": None}


def test_halting_a_bimanual_subtask_cancels_the_running_skills_and_frees_the_arms():
    world = World(duration=5)
    tree = subtask_tree(bimanual(Relation.CONTAINS), world.skills())
    for n in range(1, 4):
        world.tick = n
        tree.tick_once()
    tree.stop(Status.INVALID)
    assert set(world.of("cancel")) == {"hold bowl", "lift milk"}
    assert py_trees.blackboard.Blackboard.get("/hands/holders") == {"right": None, "left": None}


class Report(py_trees.behaviour.Behaviour):
    """A user's own leaf reading the selector's records from the blackboard."""

    def __init__(self, key):
        super().__init__(name="report")
        self.reader = self.attach_blackboard_client(name="report")
        self.reader.register_key(key, access=py_trees.common.Access.READ)
        self.key, self.seen = key, None

    def update(self):
        self.seen = self.reader.get(self.key)
        return Status.SUCCESS


def test_embedded_in_a_users_tree_with_a_check_before_and_a_report_after():
    world = cleanup_world()
    check = py_trees.behaviours.Success(name="table in reach")
    report = Report("/admissible/clean_up/done")
    selector = build_tree(cleanup_structure(), world.skills(), name="clean up")
    mission = py_trees.composites.Sequence("mission", memory=True, children=[check, selector, report])
    tree = py_trees.trees.BehaviourTree(mission)
    for n in range(1, 60):
        world.tick = n
        tree.tick()
        if mission.status != Status.RUNNING:
            break
    assert mission.status == Status.SUCCESS
    assert report.seen == ["soy_milk", "cereal_bars", "rusk"] == list(selector.done)
    assert world.of("fail") == ["lift cereal_bars"]


def test_embedded_below_a_higher_priority_branch_it_is_halted_and_later_starts_afresh():
    world = cleanup_world(duration=3)
    alarm = {"on": False}
    class Alarm(py_trees.behaviour.Behaviour):
        def update(self):
            return Status.RUNNING if alarm["on"] else Status.FAILURE

    selector = build_tree(cleanup_structure(), world.skills(), name="clean up")
    root = py_trees.composites.Selector("root", memory=False, children=[Alarm("alarm"), selector])
    for n in range(1, 4):
        world.tick = n
        root.tick_once()
    assert selector.running == ("soy_milk",)
    alarm["on"] = True
    world.tick = 4
    root.tick_once()
    assert selector.status == Status.INVALID and world.of("cancel") == ["drop soy_milk"]
    alarm["on"] = False
    for n in range(5, 60):
        world.tick = n
        root.tick_once()
        if root.status != Status.RUNNING:
            break
    assert root.status == Status.SUCCESS and selector.done == ("soy_milk", "cereal_bars", "rusk")


def test_a_skill_preferring_an_arm_the_robot_lacks_fails_with_a_reason():
    world = World()

    def lift_third(action, obj, hand):
        hand.prefer = "third"
        return world.skills()["lift"](action, obj, hand)

    root = build_tree(TaskStructure(subtasks=(lift_drop("S1", "rusk"),)), {"lift": lift_third, "drop": world.skills()["drop"]}, retries=1)
    tick_until_done(root, world=world)
    assert root.feedback_message == "deadlock: rusk failed 1 time (no arm 'third' (arms: right, left))"


@pytest.mark.parametrize("max_concurrent", [1, 2])
def test_a_bimanual_subtask_on_a_one_armed_robot_is_an_error_at_build_time(max_concurrent):
    """It could never start: its second thread would wait for an arm for ever."""
    structure = TaskStructure(subtasks=(bimanual(Relation.EQUALS),))
    with pytest.raises(TreeBuildError, match=r"subtask milk: its 2 threads need as many arms, the robot has 1 \(right\)"):
        build_tree(structure, World().skills(), arms=("right",), max_concurrent=max_concurrent)
