"""Scenes for the robot_sim tests: the clean-up scene of the paper and small variations of it."""

import json
import pathlib

import pytest

from robot_sim.scene import load_scene, scene_from_dict
from robot_sim.robot import Robot
from tasks.cleanup.arena import cleanup_world

CLEANUP_SCENE = pathlib.Path(__file__).parents[2] / "tasks" / "cleanup" / "scene.json"


@pytest.fixture
def cleanup_path() -> pathlib.Path:
    return CLEANUP_SCENE


@pytest.fixture
def cleanup_doc() -> dict:
    return json.loads(CLEANUP_SCENE.read_text())


@pytest.fixture
def robot() -> Robot:
    """The robot in a fresh clean-up world."""
    return Robot(cleanup_world(load_scene(CLEANUP_SCENE)))


@pytest.fixture
def make_robot(cleanup_doc):
    """A robot in the clean-up scene plus extra objects (JSON object dicts)."""

    def make(*extra: dict) -> Robot:
        doc = dict(cleanup_doc, objects=cleanup_doc["objects"] + list(extra))
        return Robot(cleanup_world(scene_from_dict(doc, "test scene")))

    return make
