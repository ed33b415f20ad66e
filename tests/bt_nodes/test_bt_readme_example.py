"""The README's embedding example, run as written: instant skills keep the paper's recovery order."""

import networkx as nx
import py_trees
from py_trees.common import Status

from bt_nodes import AdmissibleSubtaskSelector


class Clear(py_trees.behaviour.Behaviour):
    """A stand-in skill that fails once, "not visible", when ``hidden``."""

    def __init__(self, name, hidden=False):
        super().__init__(name)
        self.hidden = hidden

    def update(self):
        if self.hidden:
            self.hidden = False
            self.feedback_message = "not visible"
            return Status.FAILURE
        return Status.SUCCESS


def test_instant_children_retry_the_deferred_one_after_a_success_in_the_same_tick():
    selector = AdmissibleSubtaskSelector(
        "clean up", nx.DiGraph([("soy_milk", "rusk")]),
        [Clear("cereal_bars", hidden=True), Clear("soy_milk"), Clear("rusk")],
        order=["cereal_bars", "soy_milk", "rusk"],
    )
    root = py_trees.composites.Sequence("mission", memory=True, children=[selector])
    tree = py_trees.trees.BehaviourTree(root)
    tree.tick()
    assert root.status == Status.SUCCESS  # all in one tick: every child finishes at once
    assert selector.done == ("soy_milk", "cereal_bars", "rusk")
    assert selector.attempts == {"cereal_bars": 1, "soy_milk": 1, "rusk": 1}  # the wait spent none
    assert [(a.child, a.status) for a in selector.history] == [
        ("cereal_bars", "deferred"), ("soy_milk", "success"), ("cereal_bars", "success"), ("rusk", "success")]
    assert selector.failures == {} and selector.deferrals == {"cereal_bars": 1}
