"""Actions shared by several subtasks: a hold is held in each, any other action runs once (bt_nodes.shared)."""

from collections import Counter

from py_trees.common import Status

from bt_fakes import Skill, World, tick_until_done
from bt_nodes import Occurrence, RunOnce, build_tree
from bt_nodes.shared import occurrences
from ttm.allen import Relation
from ttm.structure import FixedRelation, Subtask, TaskStructure

POUR = ("lift board", "pour board", "place board")


def pour_with(sid: str, partner: str, relation: Relation) -> Subtask:
    """The pour thread with one partner thread: ``partner relation pour board``."""
    relations = [FixedRelation(a, Relation.MEETS, b) for a, b in zip(POUR, POUR[1:])]
    relations.append(FixedRelation(partner, relation, "pour board"))
    return Subtask(sid, partner.split()[1], tuple(sorted((*POUR, partner))), (POUR, (partner,)), "bimanual",
                   tuple(r.basic() for r in relations))


def shared_pour() -> TaskStructure:
    """What inference gave before step 4's rule: one pour thread copied into two subtasks, each with a hold."""
    return TaskStructure((pour_with("S1", "hold bowl", Relation.CONTAINS), pour_with("S2", "hold cup", Relation.CONTAINS)))


def run(structure, world, **options):
    verbs = {a.split()[0] for s in structure.subtasks for a in s.actions}
    skills = {v: (lambda action, obj, hand, v=v: Skill(world, v, action, obj, hand)) for v in verbs}
    root = build_tree(structure, skills, arms=("a0", "a1", "a2", "a3"), retries=2, **options)
    tick_until_done(root, limit=500, world=world)
    return root


def test_holds_are_held_in_each_subtask_and_other_shared_actions_are_one_occurrence():
    structure = shared_pour()
    assert structure.subtask("S1").spans("hold bowl") and not structure.subtask("S1").spans("pour board")
    assert sorted(occurrences(structure)) == sorted(POUR)
    hold = TaskStructure((pour_with("S1", "hold bowl", Relation.CONTAINS),
                          Subtask("S2", "x", ("hold bowl", "wipe x"), (("hold bowl",), ("wipe x",)), "bimanual",
                                  (FixedRelation("hold bowl", Relation.CONTAINS, "wipe x"),))))
    assert occurrences(hold) == {}  # a hold that spans a partner in each subtask is held in each


def test_one_subtask_after_the_other_runs_the_shared_thread_once():
    world = World(duration=2)
    root = run(shared_pour(), world)
    assert root.status == Status.SUCCESS
    assert Counter(world.of("start")) == Counter({**{a: 1 for a in POUR}, "hold bowl": 1, "hold cup": 1})
    s2 = [c for c in root.children if c.name == "cup"][0]
    skipped = [b for b in s2.iterate() if isinstance(b, RunOnce)]
    assert {b.feedback_message for b in skipped} == {f"{a}: done in bowl" for a in POUR}


def test_concurrent_subtasks_the_second_waits_for_the_first_one_s_run():
    world = World(duration=3)
    root = run(shared_pour(), world, max_concurrent=2)
    assert root.status == Status.SUCCESS
    starts = Counter(world.of("start"))
    assert all(starts[a] == 1 for a in POUR) and starts["hold bowl"] == starts["hold cup"] == 1
    # both holds ran at once, around the one pour
    (t_bowl,), (t_cup,) = ([t for t, e, a, _ in world.events if e == "start" and a == h] for h in ("hold bowl", "hold cup"))
    pour_end = [t for t, e, a, _ in world.events if e == "end" and a == "pour board"][0]
    assert max(t_bowl, t_cup) < pour_end


class FailsFirst(Skill):
    """Fails its first run in the world ("slipped"), then works."""

    def update(self):
        if "slipped" not in self.world.in_box:
            self.world.in_box.append("slipped")
            self.feedback_message = "slipped"
            self.world.log("fail", self.name, None)
            return Status.FAILURE
        return super().update()


def test_a_failed_run_frees_the_occurrence_and_the_retry_runs_it():
    world = World(duration=1)
    structure = shared_pour()
    skills = {v: (lambda action, obj, hand, v=v: (FailsFirst if action == "pour board" else Skill)(world, v, action, obj, hand))
              for v in ("lift", "pour", "place", "hold")}
    root = build_tree(structure, skills, arms=("a0", "a1"), retries=2)
    tick_until_done(root, limit=500, world=world)
    assert root.status == Status.SUCCESS
    assert world.of("fail") == ["pour board"]
    # the failed attempt ran lift and pour; its retry runs the thread again, the other subtask passes over it
    assert Counter(world.of("end"))["pour board"] == 1 and Counter(world.of("end"))["place board"] == 1


def test_halting_the_owner_frees_the_occurrence():
    world = World(duration=5)
    occurrence = Occurrence("pour board")
    copy = RunOnce("S1", Skill(world, "pour", "pour board", "board", None), occurrence)
    other = RunOnce("S2", Skill(world, "pour", "pour board", "board", None), occurrence)
    copy.tick_once()
    assert occurrence.owner == "S1" and copy.status == Status.RUNNING
    other.tick_once()
    assert other.status == Status.RUNNING and other.feedback_message == "waiting for S1 to pour board"
    copy.stop(Status.INVALID)
    assert occurrence.owner is None and world.of("cancel") == ["pour board"]
    for _ in range(5):
        other.tick_once()
    assert other.status == Status.SUCCESS and occurrence == Occurrence("pour board", "S2", True)
