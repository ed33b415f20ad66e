"""Shared actions after step 4's split: a spanning hold is held in each half, a sequential action is in
exactly one subtask, and a tree built from the structure executes every action occurrence once (a hold
once per subtask that holds it, any other action once), also from a structure that shares sequential
actions (the real takes' structure from before step 4's rule)."""

import json
import pathlib
from collections import Counter

import py_trees
import pytest
from py_trees.common import Status

from bt_nodes import build_tree
from tests.bt_nodes.bt_fakes import Skill, World
from ttm.allen import Relation
from ttm.demonstration import Demonstration, Segment, load_demonstrations
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.structure import TaskStructure

ROOT = pathlib.Path(__file__).resolve().parents[2]
# The real KIT takes live in shared/ beside the checkout (CI), or two levels up from a worktree.
BIMACS = next((d / "shared" / "data" / "bimacs_cereals" for d in (ROOT.parent, ROOT.parent.parent)
               if (d / "shared" / "data" / "bimacs_cereals").is_dir()), ROOT.parent / "shared" / "data" / "bimacs_cereals")
HOLDS = {Relation.CONTAINS, Relation.STARTED_BY, Relation.FINISHED_BY, Relation.EQUALS}
BEFORE_RULE = pathlib.Path(__file__).parent / "fixtures" / "bimacs_cereals_structure_before_split_rule.json"
"""``ttm infer`` of the 30 real takes by the code before step 4's rule (commit dfe90f9): the thread
``lift -> pour -> place cuttingboard`` is in four subtasks, ``hold bowl -> place bowl`` in three."""


def seg(t0, t1, action):
    verb, _, obj = action.partition(" ")
    return Segment(t0, t1, verb, obj or None)


def model_of(demos):
    m = TemporalTaskModel()
    m.update(demos)
    return m


def three_pours_share_a_hold(k):
    """KIT style: the left hand holds the bowl while the right lifts, pours and places three things."""
    order = [("cereals", "milk", "banana"), ("milk", "cereals", "banana"), ("banana", "cereals", "milk")][k % 3]
    right, left, t = [], [], 0.0
    for thing in order:
        left.append((t + 0.6, t + 3.6 + 0.05 * k, "hold bowl"))
        right += [(t, t + 1, f"lift {thing}"), (t + 1, t + 3, f"pour {thing}"), (t + 3, t + 4, f"place {thing}")]
        t += 5.5
    return Demonstration(f"kit{k}", {"left": tuple(seg(*s) for s in left), "right": tuple(seg(*s) for s in right)})


def pour_shared_by_two_partners(k):
    """KIT style: one pour thread that two partner threads relate to (the left hand holds the bowl during
    the pour, then wipes the table while the right places the board)."""
    d = 0.05 * k
    right = [(0, 1, "lift cuttingboard"), (1, 3 + d, "pour cuttingboard"), (3 + d, 6.5, "place cuttingboard")]
    left = [(0.4, 3.6 + d, "hold bowl"), (4.6, 5.8, "wipe table")]
    return Demonstration(f"pour{k}", {"left": tuple(seg(*s) for s in left), "right": tuple(seg(*s) for s in right)})


def assert_only_holds_are_shared(structure):
    """An action in several subtasks holds over a partner in each of them; every other action is in one."""
    where = Counter(a for s in structure.subtasks for a in s.actions)
    for action in (a for a, n in where.items() if n > 1):
        for s in structure.subtask_of(action):
            assert any(s.relation(action, b) in HOLDS for b in s.actions if b != action), (action, s.id)


def occurrences(structure):
    """How often each action must run: once per subtask for a hold (it spans a partner in each of its
    subtasks), once for any other action."""
    return Counter({a: len(ss) if all(s.spans(a) for s in ss) else 1
                    for a in {a for s in structure.subtasks for a in s.actions}
                    for ss in [structure.subtask_of(a)]})


def run_with_fake_skills(structure, arms=("left", "right"), max_concurrent=1):
    world = World(duration=1)
    verbs = {a.split()[0] for s in structure.subtasks for a in s.actions}
    skills = {v: (lambda action, obj, hand, v=v: Skill(world, v, action, obj, hand)) for v in verbs}
    root = build_tree(structure, skills, arms=arms, retries=1, max_concurrent=max_concurrent)
    for _ in range(2_000):
        root.tick_once()
        world.tick += 1
        if root.status in (Status.SUCCESS, Status.FAILURE):
            break
    return root, world


def test_three_pours_share_one_hold_held_in_each():
    s = infer(model_of([three_pours_share_a_hold(k) for k in range(9)]))
    pours = [f"pour {x}" for x in ("banana", "cereals", "milk")]
    assert sorted(len(s.subtask_of(p)) for p in pours) == [1, 1, 1]
    assert len({s.subtask_of(p)[0].id for p in pours}) == 3
    assert len(s.subtask_of("hold bowl")) == 3
    assert_only_holds_are_shared(s)
    root, world = run_with_fake_skills(s)
    assert root.status == Status.SUCCESS
    assert Counter(world.of("start")) == occurrences(s) and occurrences(s)["hold bowl"] == 3


def test_a_pour_thread_shared_by_two_partners_goes_to_one_subtask():
    s = infer(model_of([pour_shared_by_two_partners(k) for k in range(8)]))
    thread = ("lift cuttingboard", "pour cuttingboard", "place cuttingboard")
    assert all(len(s.subtask_of(a)) == 1 for a in thread)
    home = s.subtask_of("pour cuttingboard")[0]
    assert thread in home.threads and "hold bowl" in home.actions  # fixed most strongly to the hold
    assert [t.actions for t in s.subtask_of("wipe table")] == [("wipe table",)]
    assert_only_holds_are_shared(s)
    root, world = run_with_fake_skills(s)
    assert root.status == Status.SUCCESS and Counter(world.of("start")) == occurrences(s)


@pytest.mark.skipif(not BIMACS.is_dir(), reason="the real KIT bimacs takes live outside the repository")
def test_real_bimacs_cereals_takes():
    s = infer(model_of(load_demonstrations(BIMACS)))
    assert_only_holds_are_shared(s)
    # before the rule, this thread (pour the banana) was in four subtasks, one of them multimanual
    assert all(len(s.subtask_of(f"{v} cuttingboard")) == 1 for v in ("lift", "pour", "place"))
    effective = ["cut knife", "pour cuttingboard", "pour cereals", "pour bottle"]
    assert all(len(s.subtask_of(a)) == 1 for a in effective)
    assert len({s.subtask_of(a)[0].id for a in effective}) == 4
    most = max(len(t.threads) for t in s.subtasks)
    root, world = run_with_fake_skills(s, arms=tuple(f"arm{k}" for k in range(max(2, most))))
    assert root.status == Status.SUCCESS
    assert Counter(world.of("start")) == occurrences(s)
    assert occurrences(s) == Counter(a for t in s.subtasks for a in t.actions)  # only holds are shared


@pytest.mark.parametrize("max_concurrent", [1, 2])
def test_a_structure_sharing_sequential_actions_still_runs_each_occurrence_once(max_concurrent):
    s = TaskStructure.from_dict(json.loads(BEFORE_RULE.read_text()))
    assert len(s.subtask_of("pour cuttingboard")) == 4 and len(s.subtask_of("place bowl")) == 3
    most = max(len(t.threads) for t in s.subtasks)
    root, world = run_with_fake_skills(s, arms=tuple(f"arm{k}" for k in range(2 * most)), max_concurrent=max_concurrent)
    assert root.status == Status.SUCCESS
    starts = Counter(world.of("start"))
    assert starts == occurrences(s)
    assert starts["pour cuttingboard"] == starts["place bowl"] == 1
