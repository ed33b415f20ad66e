"""Live model updates: ``constraints=lambda: infer(model)`` and a mid-run demonstration or ``forbid``."""

from py_trees.common import Status

from bt_fakes import cleanup_world, tick_until_done
from bt_nodes import build_tree
from ttm.demonstration import Demonstration, Segment
from ttm.inference import infer
from ttm.model import TemporalTaskModel

DEMONSTRATED = ("cereal_bars", "soy_milk", "rusk")


def demo(name: str, objects, weight: float = 1.0) -> Demonstration:
    """Lift meets drop per object, one object after the other, one hand."""
    segments = []
    for k, obj in enumerate(objects):
        t = 3.0 * k
        segments += [Segment(t, t + 1.0, "lift", obj), Segment(t + 1.0, t + 2.0, "drop", obj)]
    return Demonstration(name=name, tracks={"right": tuple(segments)}, weight=weight)


def synthetic_model() -> TemporalTaskModel:
    """The paper's 9 synthetic demonstrations, all cereal bars, soy milk, rusk."""
    model = TemporalTaskModel()
    model.update(demo(f"synthetic {i}", DEMONSTRATED) for i in range(9))
    return model


def test_a_demonstration_added_mid_run_unblocks_the_next_choice():
    """Section V-C: the strict model cannot get round the hidden cereal bars; the weighted human
    demonstration (soy milk first) arrives while the robot retries, and the next choice is the soy milk."""
    model = synthetic_model()
    world = cleanup_world()
    root = build_tree(infer(model), world.skills(), name="clean up", constraints=lambda: infer(model), clock=lambda: world.tick)
    world.tick = 1
    root.tick_once()  # nothing else could progress: the wait counts as a failure, retried a tick later
    assert root.feedback_message == "retrying cereal_bars at 2 (not visible)"
    model.add(demo("human", ("soy_milk", "rusk", "cereal_bars"), weight=9.0))
    tick_until_done(root, world=world)
    assert root.status == Status.SUCCESS
    assert root.done == ("soy_milk", "cereal_bars", "rusk")
    assert root.attempts["cereal_bars"] == 2


def test_a_forbid_mid_run_changes_the_next_choice():
    """While the soy milk is cleared, the user says "never clear the cereal bars before the rusk"."""
    model = synthetic_model()
    model.add(demo("human", ("soy_milk", "rusk", "cereal_bars"), weight=9.0))
    world = cleanup_world(duration=3)
    root = build_tree(infer(model), world.skills(), name="clean up", constraints=lambda: infer(model))
    world.tick = 1
    root.tick_once()
    assert root.running == ("soy_milk",) and root.deferred == {"cereal_bars": "not visible"}
    for a in ("lift", "drop"):
        for b in ("lift", "drop"):
            model.forbid(f"{a} cereal_bars", "before", f"{b} rusk")
    tick_until_done(root, world=world)
    assert root.status == Status.SUCCESS
    assert root.done == ("soy_milk", "rusk", "cereal_bars")  # without the forbid: cereal bars, then rusk


def test_without_the_forbid_the_cereal_bars_come_second():
    model = synthetic_model()
    model.add(demo("human", ("soy_milk", "rusk", "cereal_bars"), weight=9.0))
    world = cleanup_world(duration=3)
    root = build_tree(infer(model), world.skills(), name="clean up", constraints=lambda: infer(model))
    tick_until_done(root, world=world)
    assert root.done == ("soy_milk", "cereal_bars", "rusk")
